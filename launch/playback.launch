<launch>
  <!-- A recorded run (record:=true, launch/record.launch) played back into a live navigation
       node and its costmaps, which re-plan on the recorded data in simulated time:
       rosbag play with its clock option publishes the bag's time on /clock and /use_sim_time is set, so
       rospy's clock, rates and timers (the control loop, the costmaps' updates) follow the bag.

       The live stack runs in the namespace ns (replay/): its cmd_vel, plans, ~stats, costmaps
       and action topics are replay/..., next to the recorded ones, never mixed with them. Its
       inputs are the recorded topics: tf, the map, the laser, odometry and the tracked
       obstacles (or, tracker:=true, the tracker re-estimating them from the recorded scans);
       the goal is the recorded move_base/current_goal (each goal the recorded node accepted),
       given to the live node as its move_base_simple/goal.

       roslaunch npfield_ros1 playback.launch bag:=$HOME/.ros/npfield_bags/npfield_....bag
       (a bag written by npfield replay with an output bag holds replay/ topics already: play the recorded one). -->
  <arg name="bag"/>
  <arg name="ns" default="replay"/>
  <arg name="local_planner" default="npfield_ros1/NPFieldGPT"/>
  <arg name="global_planner" default="npfield_ros1/ThetaStar"/>
  <arg name="map_source" default="cartographer"/>  <!-- cartographer | rtabmap: which recorded map the costmaps read -->
  <arg name="footprint" default="folded"/>
  <arg name="tracker" default="false"/>  <!-- true: obstacles from the recorded scans by the tracker, not as recorded -->
  <arg name="rate" default="1.0"/>  <!-- playback speed -->
  <arg name="start" default="0.0"/>  <!-- s into the bag -->
  <arg name="delay" default="5.0"/>  <!-- s before playing: the live nodes (the model) come up first -->
  <param name="/use_sim_time" value="true"/>

  <!-- The live stack's inputs are the recorded topics. -->
  <remap from="/$(arg ns)/map" to="/map"/>
  <remap from="/$(arg ns)/map_updates" to="/map_updates"/>
  <remap from="/$(arg ns)/rtabmap/grid_map" to="/rtabmap/grid_map"/>
  <remap from="/$(arg ns)/rtabmap_local/grid_map" to="/rtabmap_local/grid_map"/>
  <remap from="/$(arg ns)/front/scan" to="/front/scan"/>
  <remap from="/$(arg ns)/odometry/filtered" to="/odometry/filtered"/>
  <remap from="/$(arg ns)/obstacles" to="/obstacles" unless="$(arg tracker)"/>
  <remap from="/$(arg ns)/move_base_simple/goal" to="/move_base/current_goal"/>

  <include file="$(find npfield_ros1)/launch/move_base.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="map_source" value="$(arg map_source)"/>
    <arg name="base_local_planner" value="$(arg local_planner)"/>
    <arg name="base_global_planner" value="$(arg global_planner)"/>
    <arg name="footprint" value="$(arg footprint)"/>
  </include>
  <group ns="$(arg ns)" if="$(arg tracker)">
    <include file="$(find npfield_ros1)/launch/tracker.launch">
      <arg name="map_source" value="$(arg map_source)"/>
    </include>
  </group>
  <node pkg="rosbag" type="play" name="player" output="screen" required="true"
        args="--clock --rate $(arg rate) --start $(arg start) --delay $(arg delay) $(arg bag)"/>
</launch>
