<launch>
  <!-- The driver shim between a planner's cmd_vel and husky_velocity_controller/cmd_vel. -->
  <node pkg="npfield_ros1" type="husky_shim" name="husky_shim" output="screen">
    <param name="cmd_vel_timeout" value="0.25"/>
    <param name="rate" value="50.0"/>
  </node>
</launch>
