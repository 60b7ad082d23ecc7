# Simulated Husky world on an office floor (husky_sim node, private namespace; see
# SimNodeConfig in src/npfield_ros1/ros/sim_node.py and WorldConfig in
# src/npfield_ros1/sim/world.py). Units: m, s, rad. A generated 12.8 m office (seed 4): the
# Husky in the south-west room facing north, below the 1.35 m doorway (x 3.95-5.3) in the
# wall at y = 4.15-4.25 that leads into the empty north-west room; no walkers (the doorway
# is the scene). sim_navigation.launch sim_config:=$(find npfield_ros1)/config/sim_office.yaml
map_source: rtabmap               # cartographer | rtabmap (launch arg map_source)
map_period: 1.0                   # s between /map publications (cartographer_occupancy_grid_node)
world:
  map: {generator: office, seed: 4, size: 12.8, resolution: 0.05}
  start: [5.3, 1.2, 1.5707963]    # 0.7 m from the desk to the west, 1.0 m from the wall to the east
  footprint: husky_folded
  physics_rate: 50.0
  laser: {fov: 4.71238898, resolution_deg: 0.5, range_max: 10.0, noise: 0.01, rate: 10.0}
  walkers: []
global_map: {resolution: 0.05, observed_band: 0.3}
local_grid: {size: 8.0, resolution: 0.05, rate: 5.0}
