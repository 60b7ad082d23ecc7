<launch>
  <!-- Everything around the planner in simulation: world + SLAM interface, tracker, shim. -->
  <arg name="map_source" default="cartographer"/>
  <include file="$(find npfield_ros1)/launch/sim.launch"><arg name="map_source" value="$(arg map_source)"/></include>
  <include file="$(find npfield_ros1)/launch/tracker.launch"><arg name="map_source" value="$(arg map_source)"/></include>
  <include file="$(find npfield_ros1)/launch/husky_base.launch"/>
</launch>
