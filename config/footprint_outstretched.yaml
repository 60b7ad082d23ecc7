# The costmaps' footprint with the manipulator outstretched forward (footprints.yaml's
# husky_arm; a unit test keeps the two equal). Loaded after costmap_common.yaml by
# launch/costmaps.launch footprint:=outstretched; the navigation node hands the local
# costmap's footprint to the local planner, as move_base does.
footprint: [[-0.5, -0.33], [-0.5, 0.33], [0.5, 0.33], [0.5, 0.10], [1.1, 0.10], [1.1, -0.10], [0.5, -0.10], [0.5, -0.33]]
# Its height band (footprints.yaml's husky_arm): body and arm up to the arm's top, so a
# static OctoMap's table top at arm height is an obstacle to this footprint.
footprint_height_band: [0.10, 1.00]
