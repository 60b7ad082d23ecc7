# obstacle_tracker node (private namespace; TrackerNodeConfig in
# src/npfield_ros1/ros/obstacle_tracker_node.py, TrackerConfig in src/npfield_ros1/tracking/tracker.py).
map_frame: map
transform_timeout: 0.1
# With octomap_file (tracker.launch octomap_file:=PATH): the band of this footprint
# (footprints.yaml height_bands) projected at this resolution [m] is the static map. The
# folded base's band: it holds the laser's scan plane, whatever footprint the costmaps use.
octomap_footprint: husky_folded
octomap_resolution: 0.05
tracker:
  static_margin: 0.2
  cluster_distance: 0.25
  min_points: 3
  length: 0.7
  width: 0.5
  gate: 0.8
  accel_noise: 1.0
  maneuver_accel_noise: 8.0
  model_switch: 0.1
  measurement_noise: 0.05
  confirm_hits: 3
  max_coast: 1.5
  max_coast_unseen: 4.0
  coast_window: 1.0
