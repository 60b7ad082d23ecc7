# Shared by the global and the local costmap, as husky_navigation's costmap_common.yaml
# (its footprint, ranges and layer sections; plugin type names may be costmap_2d's or
# this package's). Units: m, s, Hz.
footprint: [[-0.5, -0.33], [-0.5, 0.33], [0.5, 0.33], [0.5, -0.33]]
footprint_padding: 0.01
# The footprint's height band [z_min, z_max] (m; footprints.yaml's husky_folded, a unit test
# keeps them equal): an OctoMap static map (static/octomap_file) is projected over it.
footprint_height_band: [0.10, 0.60]

robot_base_frame: base_link
update_frequency: 4.0
publish_frequency: 3.0
transform_tolerance: 0.5

resolution: 0.05

obstacle_range: 5.5
raytrace_range: 6.0

# layer definitions
static:
    map_topic: map   # relative: move_base's namespace (/map on a single robot, /husky1/map under ns husky1)
    subscribe_to_updates: true
    # Cartographer publishes occupied cells as round(100 p) with p in [0.75, 0.97], never 100:
    # costmap_2d's default threshold (100) would leave its walls free. 65 is map_server's
    # occupied_thresh (and the tracker's); RTAB-Map's ternary 100 is lethal either way.
    lethal_cost_threshold: 65
    # An OctoMap (.bt / .ot) instead of the map topic: its voxels in footprint_height_band
    # projected at the costmap's resolution (costmaps.launch octomap_file:=PATH sets it).
    octomap_file: ""
    octomap_frame: map

obstacles_laser:
    observation_sources: laser rtabmap_local
    laser: {data_type: LaserScan, clearing: true, marking: true, topic: front/scan, inf_is_valid: true, expected_update_rate: 0.5}
    # RTAB-Map's local grid as a second source (this package's OccupancyGrid source; unused with Cartographer)
    rtabmap_local: {data_type: OccupancyGrid, clearing: true, marking: true, topic: rtabmap_local/grid_map}

dynamic_obstacles:
    topic: obstacles
    margin: 0.15
    max_age: 0.5
    max_unseen: 1.5

inflation:
    inflation_radius: 1.0
