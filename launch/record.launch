<launch>
  <!-- rosbag record of what the planner reads and writes: the one topic list behind every
       launch file's record:=true (husky_npfield.launch, sim_navigation.launch). Include it in
       the robot's namespace group with that namespace as ns; /tf and /tf_static are global.

       Inputs: tf, the SLAM maps, both costmaps with their updates, odometry, the front laser,
       the tracked obstacles. Outputs: cmd_vel (npfield/cmd_vel in front of the driver shim),
       the global and local plans, ~stats, move_base's action topics, /diagnostics. That is
       what `npfield replay` rebuilds the planner's inputs from and what rosbag play feeds
       into launch/playback.launch.

       The bag: <record_dir>/<bag_prefix>_<date>.bag, LZ4-compressed; the folder is made when
       it does not exist. -->
  <arg name="ns" default="/"/>  <!-- the robot namespace the group is in: the bag's topic names are absolute -->
  <arg name="local_planner" default="npfield_ros1/NPFieldGPT"/>  <!-- its plans are move_base/<name>/*_plan -->
  <arg name="record_dir" default="$(optenv ROS_HOME ~/.ros)/npfield_bags"/>
  <arg name="bag_prefix" default="npfield"/>
  <arg name="extra_topics" default=""/>  <!-- more topics, space separated, absolute (sim_navigation.launch: the ground truth) -->
  <arg name="planner_name" value="$(eval local_planner.split('/')[-1])"/>
  <!-- rosbag stores a topic under the name it was given: relative names would lose the namespace. -->
  <arg name="p" value="$(eval '/' + ns.strip('/') + '/' if ns.strip('/') else '/')"/>
  <node pkg="npfield_ros1" type="bag_record" name="record" output="screen"
        args="$(arg record_dir) $(arg bag_prefix) --lz4
              /tf /tf_static $(arg p)map $(arg p)map_updates $(arg p)rtabmap/grid_map $(arg p)rtabmap_local/grid_map
              $(arg p)move_base/global_costmap/costmap $(arg p)move_base/global_costmap/costmap_updates
              $(arg p)move_base/local_costmap/costmap $(arg p)move_base/local_costmap/costmap_updates
              $(arg p)move_base/local_costmap/footprint
              $(arg p)odometry/filtered $(arg p)front/scan $(arg p)obstacles
              $(arg p)cmd_vel $(arg p)npfield/cmd_vel
              $(arg p)move_base/$(arg planner_name)/global_plan $(arg p)move_base/$(arg planner_name)/local_plan
              $(arg p)move_base/stats
              $(arg p)move_base/goal $(arg p)move_base/cancel $(arg p)move_base/result $(arg p)move_base/feedback
              $(arg p)move_base/status $(arg p)move_base_simple/goal $(arg p)move_base/current_goal
              /diagnostics $(arg extra_topics)"/>
</launch>
