<launch>
  <!-- The reference footprint potential of the SLAM map, for RViz or a check of the models. -->
  <arg name="map_source" default="cartographer"/>
  <arg name="footprint" default="husky_folded"/>
  <arg name="heading" default="0.0"/>
  <arg name="respawn" default="false"/>  <!-- true: roslaunch restarts it after 1 s if it dies -->
  <node pkg="npfield_ros1" type="reference_potential" name="reference_potential" output="screen"
        respawn="$(arg respawn)" respawn_delay="1.0">
    <param name="footprint" value="$(arg footprint)"/>
    <param name="heading" value="$(arg heading)"/>
    <param name="resolution" value="0.1"/>
    <remap from="map" to="rtabmap/grid_map" if="$(eval map_source == 'rtabmap')"/>
  </node>
</launch>
