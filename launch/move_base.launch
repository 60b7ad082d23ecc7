<launch>
  <!-- Drop-in for husky_navigation's move_base.launch: the navigation node as move_base and
       its two costmaps. ns: robot namespace ("/": the root, as on a single Husky). -->
  <arg name="ns" default="/"/>
  <arg name="no_static_map" default="false"/>
  <arg name="base_global_planner" default="npfield_ros1/ThetaStar"/>
  <arg name="base_local_planner" default="npfield_ros1/NPFieldGPT"/>
  <arg name="map_source" default="cartographer"/>
  <arg name="config" default="$(find npfield_ros1)/config/navigation.yaml"/>
  <arg name="footprint" default="folded"/>  <!-- folded | outstretched: the costmaps', handed to the planners -->
  <arg name="tf_prefix" default=""/>  <!-- e.g. husky1/ with ns:=husky1 (frames husky1/base_link, husky1/odom; map shared) -->
  <arg name="octomap_file" default=""/>  <!-- an OctoMap (.bt / .ot) as the costmaps' static map (costmaps.launch) -->
  <arg name="cmd_vel" default="cmd_vel"/>  <!-- where commands go (husky_npfield.launch: through the shim) -->
  <group ns="$(arg ns)">
    <node pkg="npfield_ros1" type="npfield_navigation" name="move_base" output="screen">
      <rosparam command="load" file="$(arg config)"/>
      <param name="base_global_planner" value="$(arg base_global_planner)"/>
      <param name="base_local_planner" value="$(arg base_local_planner)"/>
      <!-- without a static map, goals and the global costmap are in odom (odom_navigation_demo) -->
      <param name="global_frame" value="$(arg tf_prefix)odom" if="$(arg no_static_map)"/>
      <param name="robot_base_frame" value="$(arg tf_prefix)base_link"/>
      <remap from="cmd_vel" to="$(arg cmd_vel)"/>
    </node>
    <include file="$(find npfield_ros1)/launch/costmaps.launch">
      <arg name="map_source" value="$(arg map_source)"/>
      <arg name="no_static_map" value="$(arg no_static_map)"/>
      <arg name="footprint" value="$(arg footprint)"/>
      <arg name="tf_prefix" value="$(arg tf_prefix)"/>
      <arg name="octomap_file" value="$(arg octomap_file)"/>
    </include>
  </group>
</launch>
