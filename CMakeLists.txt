cmake_minimum_required(VERSION 3.10)
project(npfield_ros1)

find_package(catkin REQUIRED COMPONENTS rospy std_msgs nav_msgs geometry_msgs sensor_msgs diagnostic_msgs)

# The Python package lives in src/npfield_ros1 (see setup.py).
catkin_python_setup()

catkin_package(CATKIN_DEPENDS rospy std_msgs nav_msgs geometry_msgs sensor_msgs diagnostic_msgs)

catkin_install_python(PROGRAMS
  nodes/reference_potential
  nodes/husky_shim
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  add_rostest(test/rostest/reference_potential.test)
  add_rostest(test/rostest/husky_shim.test)
endif()
