<launch>
  <!-- The navigation test's scene (launch/sim_navigation.launch on the Cartographer world,
       the default scene's walkers) with the local planner local_planner: the goal across
       walker 1's track SUCCEEDED within 90 s, no ground-truth contact, a positive minimum
       clearance. Included by one navigation_plugin_*.test per plugin (navigation.test covers
       NPFieldDynamicMLP). -->
  <arg name="local_planner"/>
  <include file="$(find npfield_ros1)/launch/sim_navigation.launch">
    <arg name="map_source" value="cartographer"/>
    <arg name="local_planner" value="$(arg local_planner)"/>
  </include>
  <test test-name="test_navigation" pkg="npfield_ros1" type="test_navigation.py" time-limit="150">
    <param name="case" value="plugin"/>
  </test>
</launch>
