# Robot footprints in base_link [m], used by the dataset, the models and the planners.
# Vertices in order (either winding); validated on load (>= 3 vertices, no self-intersection).
footprints:
  # Husky A200 body with the manipulator folded: 1.0 x 0.66 m.
  husky_folded: [[-0.5, -0.33], [0.5, -0.33], [0.5, 0.33], [-0.5, 0.33]]
  # Same body with the arm outstretched forward: a 0.6 x 0.2 m bar ahead of the bumper.
  husky_arm: [[-0.5, -0.33], [0.5, -0.33], [0.5, -0.10], [1.1, -0.10], [1.1, 0.10], [0.5, 0.10], [0.5, 0.33], [-0.5, 0.33]]
# Height band [z_min, z_max] of each footprint [m above the floor, the map frame's z]: the
# OctoMap voxels overlapping it are the obstacles that footprint is planned against
# (`npfield octomap project --footprint NAME`, the costmaps' footprint_height_band).
height_bands:
  # 0.10 m: above the floor's voxels and the bumps the Husky's 0.13 m ground clearance
  # rolls over; 0.60 m: the top of the body (0.39 m) with the arm folded onto it.
  husky_folded: [0.10, 0.60]
  # The body and the outstretched arm, up to the arm's top (1.00 m): a table top (0.7-0.8 m)
  # that the folded base passes under is an obstacle here; from 0.10 m because the polygon
  # includes the body, which hits what the folded band holds.
  husky_arm: [0.10, 1.00]
