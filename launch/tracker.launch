<launch>
  <!-- Dynamic-obstacle tracker; the static map comes from the chosen SLAM interface. -->
  <arg name="map_source" default="cartographer"/>
  <arg name="config" default="$(find npfield_ros1)/config/tracker.yaml"/>
  <node pkg="npfield_ros1" type="obstacle_tracker" name="obstacle_tracker" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <remap from="map" to="rtabmap/grid_map" if="$(eval map_source == 'rtabmap')"/>
  </node>
</launch>
