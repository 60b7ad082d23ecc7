# obstacle_tracker node (private namespace; TrackerNodeConfig in
# src/npfield_ros1/ros/obstacle_tracker_node.py, TrackerConfig in src/npfield_ros1/tracking/tracker.py).
map_frame: map
transform_timeout: 0.1
tracker:
  static_margin: 0.2
  cluster_distance: 0.25
  min_points: 3
  length: 0.7
  width: 0.5
  gate: 0.8
  accel_noise: 1.0
  measurement_noise: 0.05
  confirm_hits: 3
  max_coast: 1.5
