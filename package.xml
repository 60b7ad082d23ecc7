<?xml version="1.0"?>
<package format="3">
  <name>npfield_ros1</name>
  <version>0.1.0</version>
  <description>
    Dynamic Neural Potential Field local planning for Clearpath Husky robots: reference
    potentials and their dataset, neural potential models, an MPC that uses them as a
    differentiable cost, move_base-style planner plugins, and ROS 1 nodes around them.
  </description>
  <maintainer email="npfield@example.org">npfield_ros1 maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <!-- Every Debian package `make setup` installs (Makefile APT_PACKAGES) is declared here
       by its rosdep key (test/unit/test_package_xml.py checks it). The Python wheels
       pinned in requirements.txt (torch CPU, casadi, opencv, filterpy, pytorch-mppi,
       rosbags, numba, tqdm, matplotlib) are installed into the venv by `make setup`: their
       pinned versions have no rosdep keys. -->
  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend>cmake</buildtool_depend>
  <buildtool_depend>python3-catkin-pkg</buildtool_depend>
  <build_depend>rospy</build_depend>
  <build_depend>std_msgs</build_depend>
  <build_depend>nav_msgs</build_depend>
  <build_depend>geometry_msgs</build_depend>
  <build_depend>sensor_msgs</build_depend>
  <build_depend>diagnostic_msgs</build_depend>
  <build_depend>visualization_msgs</build_depend>
  <build_depend>message_generation</build_depend>
  <build_depend>genmsg</build_depend>
  <depend>dynamic_reconfigure</depend>
  <!-- npfield_ros1._octomap: a pybind11 module over liboctomap (CMakeLists.txt) -->
  <build_depend>pybind11-dev</build_depend>
  <build_depend>python3-dev</build_depend>
  <depend>octomap</depend>  <!-- Debian: liboctomap-dev -->
  <!-- generated Python messages import genpy -->
  <depend>genpy</depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rosmaster</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>rosparam</exec_depend>
  <exec_depend>rosbash</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>map_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>diagnostic_updater</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>actionlib_msgs</exec_depend>
  <exec_depend>move_base_msgs</exec_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>python3-rospkg</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rostopic</test_depend>
  <test_depend>rosnode</test_depend>
  <test_depend>rosservice</test_depend>
</package>
