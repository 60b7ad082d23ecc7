<launch>
  <!-- Dynamic-obstacle tracker; the static map comes from the chosen SLAM interface. -->
  <arg name="map_source" default="cartographer"/>
  <arg name="config" default="$(find npfield_ros1)/config/tracker.yaml"/>
  <arg name="respawn" default="false"/>  <!-- true: roslaunch restarts it after 1 s if it dies -->
  <!-- octomap_file:=PATH (.bt / .ot, in the map frame): the static map is that OctoMap's folded base band
       (~octomap_footprint), projected once at start, instead of the map topic -->
  <arg name="octomap_file" default=""/>
  <node pkg="npfield_ros1" type="obstacle_tracker" name="obstacle_tracker" output="screen"
        respawn="$(arg respawn)" respawn_delay="1.0">
    <rosparam command="load" file="$(arg config)"/>
    <param name="octomap_file" value="$(arg octomap_file)"/>
    <remap from="map" to="rtabmap/grid_map" if="$(eval map_source == 'rtabmap')"/>
  </node>
</launch>
