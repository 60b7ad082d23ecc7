<launch>
  <!-- The whole stack on the simulated Husky world: world + SLAM interface, tracker, driver
       shim and the navigation node (move_base) with its costmaps. -->
  <arg name="ns" default="/"/>
  <arg name="map_source" default="cartographer"/>
  <arg name="local_planner" default="npfield_ros1/NPFieldGPT"/>
  <arg name="global_planner" default="npfield_ros1/ThetaStar"/>
  <arg name="tracker_respawn" default="false"/>  <!-- true: roslaunch restarts a dead tracker -->
  <arg name="sim_config" default="$(find npfield_ros1)/config/sim.yaml"/>  <!-- the simulated world -->
  <arg name="nav_config" default="$(find npfield_ros1)/config/navigation.yaml"/>  <!-- the navigation node's parameters -->
  <arg name="tf_prefix" default=""/>  <!-- e.g. husky1/ next to ns:=husky1 for a fleet under one master -->
  <arg name="rviz" default="false"/>  <!-- true: RViz with rviz/npfield.rviz (rviz itself is not a dependency) -->
  <arg name="record" default="false"/>  <!-- true: a rosbag of the planner's inputs and outputs and the ground truth -->
  <arg name="record_dir" default="$(optenv ROS_HOME ~/.ros)/npfield_bags"/>  <!-- made if missing -->
  <arg name="bag_prefix" default="npfield_sim"/>  <!-- the bag: <record_dir>/<bag_prefix>_<date>.bag -->
  <arg name="gt" value="$(eval ('/' + ns.strip('/') + '/' if ns.strip('/') else '/') + 'husky_sim/ground_truth/')"/>
  <group ns="$(arg ns)">
    <include file="$(find npfield_ros1)/launch/sim_stack.launch">
      <arg name="map_source" value="$(arg map_source)"/>
      <arg name="tracker_respawn" value="$(arg tracker_respawn)"/>
      <arg name="sim_config" value="$(arg sim_config)"/>
      <arg name="tf_prefix" value="$(arg tf_prefix)"/>
    </include>
  </group>
  <include file="$(find npfield_ros1)/launch/move_base.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="map_source" value="$(arg map_source)"/>
    <arg name="base_local_planner" value="$(arg local_planner)"/>
    <arg name="base_global_planner" value="$(arg global_planner)"/>
    <arg name="tf_prefix" value="$(arg tf_prefix)"/>
    <arg name="config" value="$(arg nav_config)"/>
  </include>
  <group ns="$(arg ns)" if="$(arg record)">
    <include file="$(find npfield_ros1)/launch/record.launch">
      <arg name="ns" value="$(arg ns)"/>
      <arg name="local_planner" value="$(arg local_planner)"/>
      <arg name="record_dir" value="$(arg record_dir)"/>
      <arg name="bag_prefix" value="$(arg bag_prefix)"/>
      <arg name="extra_topics" value="$(arg gt)pose $(arg gt)walkers $(arg gt)collision $(arg gt)min_clearance"/>
    </include>
  </group>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find npfield_ros1)/rviz/npfield.rviz"/>
</launch>
