# Simulated Husky world (husky_sim node, private namespace; see SimNodeConfig in
# src/npfield_ros1/ros/sim_node.py and WorldConfig in src/npfield_ros1/sim/world.py).
# Units: m, s, rad. The default scene: a 12 m hall, the Husky at its west side facing
# east, two walkers crossing in front of it (the tracker rostest's scene) and a third
# that walks, stops and turns.
map_source: cartographer          # cartographer | rtabmap (launch arg map_source)
map_period: 1.0                   # s between /map publications (cartographer_occupancy_grid_node)
world:
  map: {generator: empty, size: 12.0, resolution: 0.05}
  start: [2.0, 6.0, 0.0]
  footprint: husky_folded
  physics_rate: 50.0
  laser: {fov: 4.71238898, resolution_deg: 0.5, range_max: 10.0, noise: 0.01, rate: 10.0}
  walkers:
    - {waypoints: [[5.0, 3.0], [9.0, 9.0]], speed: 0.6, mode: pingpong}
    - {waypoints: [[5.0, 9.0], [9.0, 3.0]], speed: 0.6, mode: pingpong, start_delay: 1.2}
    - {waypoints: [[10.5, 1.5], [10.5, 5.0], [7.0, 10.5]], speed: 0.8, pause: 2.0, mode: loop}
global_map: {resolution: 0.05, observed_band: 0.3}
local_grid: {size: 8.0, resolution: 0.05, rate: 5.0}
