<launch>
  <!-- The global and the local costmap in move_base's namespace, as move_base lays them out:
       costmap_common.yaml loaded into both, then each one's own file (Husky's layout).
       Relative topics (front/scan, obstacles) resolve in move_base's parent namespace, as in move_base.
       no_static_map:=true: the global costmap is a rolling laser window in odom (husky_navigation's
       costmap_global_laser.yaml). -->
  <arg name="map_source" default="cartographer"/>
  <arg name="namespace" default="move_base"/>
  <arg name="no_static_map" default="false"/>
  <arg name="footprint" default="folded"/>  <!-- folded | outstretched (the arm forward) -->
  <arg name="tf_prefix" default=""/>  <!-- the robot's frames: <tf_prefix>base_link, <tf_prefix>odom -->
  <!-- octomap_file:=PATH (.bt / .ot): the static layers read that OctoMap, projected over the active
       footprint's height band (footprint_height_band), instead of the SLAM map topic -->
  <arg name="octomap_file" default=""/>
  <group ns="$(arg namespace)">
    <node pkg="npfield_ros1" type="costmap" name="global_costmap" output="screen">
      <rosparam command="load" file="$(find npfield_ros1)/config/costmap_common.yaml"/>
      <rosparam command="load" file="$(find npfield_ros1)/config/costmap_global.yaml" unless="$(arg no_static_map)"/>
      <rosparam command="load" file="$(find npfield_ros1)/config/costmap_global_laser.yaml" if="$(arg no_static_map)"/>
      <rosparam command="load" file="$(find npfield_ros1)/config/footprint_outstretched.yaml" if="$(eval footprint == 'outstretched')"/>
      <param name="static/map_topic" value="rtabmap/grid_map" if="$(eval map_source == 'rtabmap')"/>
      <param name="static/subscribe_to_updates" value="false" if="$(eval map_source == 'rtabmap')"/>
      <param name="static/octomap_file" value="$(arg octomap_file)"/>
      <param name="robot_base_frame" value="$(arg tf_prefix)base_link"/>
      <param name="global_frame" value="$(arg tf_prefix)odom" if="$(arg no_static_map)"/>
    </node>
    <node pkg="npfield_ros1" type="costmap" name="local_costmap" output="screen">
      <rosparam command="load" file="$(find npfield_ros1)/config/costmap_common.yaml"/>
      <rosparam command="load" file="$(find npfield_ros1)/config/costmap_local.yaml"/>
      <rosparam command="load" file="$(find npfield_ros1)/config/footprint_outstretched.yaml" if="$(eval footprint == 'outstretched')"/>
      <param name="static/map_topic" value="rtabmap/grid_map" if="$(eval map_source == 'rtabmap')"/>
      <param name="static/subscribe_to_updates" value="false" if="$(eval map_source == 'rtabmap')"/>
      <param name="static/octomap_file" value="$(arg octomap_file)"/>
      <param name="robot_base_frame" value="$(arg tf_prefix)base_link"/>
      <param name="global_frame" value="$(arg tf_prefix)odom"/>
    </node>
  </group>
</launch>
