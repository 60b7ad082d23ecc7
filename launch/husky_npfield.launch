<launch>
  <!-- The real Husky: navigation (move_base) with its two costmaps and the walker tracker,
       next to what the robot already runs and this package does not start: the Husky
       bringup (husky_base, husky_control's twist_mux and e-stop lock, the EKF publishing
       odometry/filtered and odom -> base_link), the laser driver on front/scan, and SLAM
       (Cartographer: /map, map -> odom; RTAB-Map: /rtabmap/grid_map and, for the local
       costmap, /rtabmap_local/grid_map).

       cmd_vel: move_base's commands are twist_mux's "external" input (priority below the
       joystick and the interactive markers; the e_stop lock overrides all). shim:=true puts
       this package's driver shim (limits, watchdog, e_stop latch) in front of twist_mux: the
       navigation then publishes npfield/cmd_vel, the shim publishes cmd_vel. -->
  <arg name="ns" default="/"/>
  <arg name="tf_prefix" default=""/>  <!-- e.g. husky1/ with ns:=husky1, as multi-Husky descriptions prefix their frames -->
  <arg name="map_source" default="cartographer"/>  <!-- cartographer | rtabmap -->
  <arg name="local_planner" default="npfield_ros1/NPFieldGPT"/>
  <arg name="global_planner" default="npfield_ros1/ThetaStar"/>
  <arg name="footprint" default="folded"/>  <!-- folded | outstretched (the arm forward) -->
  <arg name="octomap_file" default=""/>  <!-- an OctoMap (.bt / .ot, e.g. octomap_server's) as the static map, banded by footprint -->
  <arg name="shim" default="false"/>
  <arg name="record" default="false"/>  <!-- true: a rosbag of the planner's inputs and outputs (launch/record.launch) -->
  <arg name="record_dir" default="$(optenv ROS_HOME ~/.ros)/npfield_bags"/>  <!-- made if missing -->
  <arg name="bag_prefix" default="npfield"/>  <!-- the bag: <record_dir>/<bag_prefix>_<date>.bag -->

  <include file="$(find npfield_ros1)/launch/move_base.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="map_source" value="$(arg map_source)"/>
    <arg name="base_local_planner" value="$(arg local_planner)"/>
    <arg name="base_global_planner" value="$(arg global_planner)"/>
    <arg name="footprint" value="$(arg footprint)"/>
    <arg name="tf_prefix" value="$(arg tf_prefix)"/>
    <arg name="octomap_file" value="$(arg octomap_file)"/>
    <arg name="cmd_vel" value="npfield/cmd_vel" if="$(arg shim)"/>
  </include>
  <group ns="$(arg ns)">
    <include file="$(find npfield_ros1)/launch/tracker.launch">
      <arg name="map_source" value="$(arg map_source)"/>
      <arg name="respawn" value="true"/>  <!-- the navigation goes on without it meanwhile (WARN) -->
      <arg name="octomap_file" value="$(arg octomap_file)"/>  <!-- its base band, whatever the footprint -->
    </include>
    <group if="$(arg shim)">
      <node pkg="npfield_ros1" type="husky_shim" name="husky_shim" output="screen">
        <param name="cmd_vel_timeout" value="0.25"/>
        <param name="rate" value="50.0"/>
        <remap from="cmd_vel" to="npfield/cmd_vel"/>
        <remap from="husky_velocity_controller/cmd_vel" to="cmd_vel"/>
      </node>
    </group>
    <!-- The run for npfield replay / bag report and launch/playback.launch: what the planner
         read and wrote (launch/record.launch has the topic list). -->
    <include if="$(arg record)" file="$(find npfield_ros1)/launch/record.launch">
      <arg name="ns" value="$(arg ns)"/>
      <arg name="local_planner" value="$(arg local_planner)"/>
      <arg name="record_dir" value="$(arg record_dir)"/>
      <arg name="bag_prefix" value="$(arg bag_prefix)"/>
    </include>
  </group>
</launch>
