# Reference-potential dataset recipe (npfield dataset generate --config config/dataset.yaml).
# Paths are relative to this file's directory. Defaults reproduce the paper's scale:
# 1000 sub-maps x 31 variants x 2 footprints x 2500 cells x 10 orientations = 1.55e9 labels.
seed: 0
num_submaps: 1000
submap_size: 50          # cells per side (5 m at 0.1 m)
resolution: 0.1          # m/cell of the sub-maps; source maps are resampled to it
footprints_file: footprints.yaml
footprints: [husky_folded, husky_arm]
potential: {w1: 0.3183098861837907, w2: 0.5, unknown_is_occupied: true}
obstacle:
  length: 0.7            # m, along its heading (a walking person with a bag)
  width: 0.5
  speed: 0.3             # m/s: the paper's walker; obstacles given without a speed move at it
  dt: 0.5                # s between horizon steps
  horizon: 10            # future positions k = 1..H
  headings: 3            # directions per sub-map, evenly spaced from a random first one
# The walker's speed, drawn per variant (each of the three headings of a sub-map): standing
# (0), the paper's 0.3, a stroll (0.8) and an office walk (1.4 m/s) as point masses, so the
# per-speed test numbers are exact speeds, and the remaining 55 % uniform over 0-1.5 m/s for
# the speeds between (a tracker's estimate is continuous). Without this section every walker
# moves at obstacle.speed (the paper's recipe, and datasets written before it).
obstacle_speeds:
  values: [0.0, 0.3, 0.8, 1.4]   # m/s
  weights: [0.1, 0.15, 0.1, 0.1] # probability of each; the rest (0.55) is uniform
  uniform: [0.0, 1.5]            # m/s
orientations:
  per_cell: 10           # random headings per query cell, as in the paper
  bins: 36               # headings are drawn from 36 bins (10 deg), rotated randomly per sub-map
splits: {train: 0.7, val: 0.15, test: 0.15}
stress_submaps: 50       # held-out (test) sub-maps that also get the direction-reversal set
shard_submaps: 100
workers: 0               # 0 = one per CPU core
sources:
  - {kind: city, count: 6, size_m: 25.6, weight: 1.0}
  - {kind: office, count: 6, size_m: 25.6, weight: 1.0}
  - {kind: file, path: ../../shared/maps/movingai/Berlin_0_256.map, weight: 0.5, optional: true}
  - {kind: file, path: ../../shared/maps/movingai/Boston_2_512.map, weight: 1.0, optional: true}
  - {kind: file, path: ../../shared/maps/movingai/NewYork_1_512.map, weight: 1.0, optional: true}
  - {kind: file, path: ../../shared/maps/indoor/intel-lab.png, resolution: 0.05, weight: 1.0, optional: true}
