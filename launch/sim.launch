<launch>
  <!-- Simulated Husky world with one SLAM interface: map_source:=cartographer | rtabmap. -->
  <arg name="map_source" default="cartographer"/>
  <arg name="config" default="$(find npfield_ros1)/config/sim.yaml"/>
  <node pkg="npfield_ros1" type="husky_sim" name="husky_sim" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <param name="map_source" value="$(arg map_source)"/>
  </node>
</launch>
