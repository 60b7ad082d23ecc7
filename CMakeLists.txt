cmake_minimum_required(VERSION 3.10)
project(npfield_ros1)

find_package(catkin REQUIRED COMPONENTS rospy std_msgs nav_msgs geometry_msgs sensor_msgs diagnostic_msgs
  visualization_msgs message_generation dynamic_reconfigure)

# The Python package lives in src/npfield_ros1 (see setup.py).
catkin_python_setup()

add_message_files(FILES DynamicObstacle.msg DynamicObstacleArray.msg NavigationStats.msg)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

# Live tuning of the local planner (npfield_ros1.cfg.NPFieldPlannerConfig).
generate_dynamic_reconfigure_options(cfg/NPFieldPlanner.cfg)

catkin_package(CATKIN_DEPENDS rospy std_msgs nav_msgs geometry_msgs sensor_msgs diagnostic_msgs
  visualization_msgs message_runtime dynamic_reconfigure)

# npfield_ros1._octomap: OctoMap files through Debian's liboctomap, a pybind11 module (Debian's
# pybind11-dev) built for the interpreter catkin was given (PYTHON_EXECUTABLE: the venv's) into
# the package's Python folder of the devel space, and installed beside the Python package.
find_package(octomap REQUIRED)
# catkin's interpreter, told to pybind11 by its own variable (it warns about catkin's PYTHON_VERSION).
set(PYBIND11_PYTHON_VERSION ${PYTHON_VERSION_MAJOR}.${PYTHON_VERSION_MINOR})
find_package(pybind11 CONFIG REQUIRED)
pybind11_add_module(npfield_octomap MODULE NO_EXTRAS src/native/octomap_binding.cpp)  # NO_EXTRAS: no LTO, no strip
set_target_properties(npfield_octomap PROPERTIES OUTPUT_NAME _octomap
  LIBRARY_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_PYTHON_DESTINATION})
target_include_directories(npfield_octomap SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(npfield_octomap PRIVATE ${OCTOMAP_LIBRARIES})
# Optimised without a build type too (catkin_make sets none): the octree iteration is the
# library's header templates, compiled here; -O0 made the projection 0.3 s on a 25 m office floor.
if(NOT CMAKE_BUILD_TYPE)
  target_compile_options(npfield_octomap PRIVATE -O2)
endif()
# NDEBUG: the library's header templates print debug lines on stderr without it.
target_compile_definitions(npfield_octomap PRIVATE NPFIELD_OCTOMAP_VERSION="${OCTOMAP_VERSION}" NDEBUG)
install(TARGETS npfield_octomap LIBRARY DESTINATION ${CATKIN_PACKAGE_PYTHON_DESTINATION})

catkin_install_python(PROGRAMS
  nodes/reference_potential
  nodes/husky_shim
  nodes/husky_sim
  nodes/obstacle_tracker
  nodes/costmap
  nodes/npfield_navigation
  nodes/bag_record
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY launch config rviz cfg models DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  add_rostest(test/rostest/reference_potential.test)
  add_rostest(test/rostest/husky_shim.test)
  add_rostest(test/rostest/sim_cartographer.test)
  add_rostest(test/rostest/sim_rtabmap.test)
  add_rostest(test/rostest/obstacle_tracker.test)
  add_rostest(test/rostest/obstacle_tracker_rtabmap.test)
  add_rostest(test/rostest/bad_input.test)
  add_rostest(test/rostest/bad_input_nodes.test)
  add_rostest(test/rostest/costmap.test)
  add_rostest(test/rostest/costmap_rtabmap.test)
  add_rostest(test/rostest/costmap_octomap.test)
  add_rostest(test/rostest/navigation.test)
  add_rostest(test/rostest/record_replay.test)
  add_rostest(test/rostest/navigation_interfaces.test)
  add_rostest(test/rostest/navigation_faults.test)
  add_rostest(test/rostest/navigation_fleet.test)
  add_rostest(test/rostest/navigation_rtabmap_office.test)
  add_rostest(test/rostest/navigation_walkers.test)
  add_rostest(test/rostest/navigation_plugin_gpt.test)
  add_rostest(test/rostest/navigation_plugin_static_mlp.test)
  add_rostest(test/rostest/navigation_plugin_mppi.test)
  add_rostest(test/rostest/navigation_plugin_ciao.test)
endif()
