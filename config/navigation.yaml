# The navigation node's move_base parameters (loaded into move_base's private namespace,
# as husky_navigation's planner.yaml). Units: Hz, s, m, rad. Per-plugin sections live in
# planners.yaml (~planners_config); the footprint comes from local_costmap/footprint.
controller_frequency: 10.0        # the MPC's 0.1 s control period
planner_frequency: 0.0            # plan for a new goal and after failures only (move_base's default)
planner_patience: 5.0
controller_patience: 5.0          # longer than a walker takes to cross in front of the robot
max_planning_retries: -1          # -1: planner_patience alone decides
oscillation_timeout: 10.0
oscillation_distance: 0.5
recovery_behavior_enabled: true
recovery_behaviors: [clear_costmaps, rotate, back_up]
recovery_walker_range: 3.0        # m: a moving tracked walker this close holds the behaviours off (they do not look at walkers)
recovery_still_speed: 0.15        # m/s: slower tracks stand, and the behaviours are checked against them as against walls
xy_goal_tolerance: 0.2            # Husky's values
yaw_goal_tolerance: 0.1
transform_tolerance: 0.5
odometry_sync_window: 0.03        # s: cycles start on the odometry message nearest their tick (50 Hz EKF: 0.02 s apart); 0: plain tick
