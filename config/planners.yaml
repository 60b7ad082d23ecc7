# Planner plugins, move_base style: choose with base_global_planner / base_local_planner.
# Each section is the plugin's config dataclass (unknown keys are errors). Units: m, s, rad.
base_global_planner: npfield_ros1/ThetaStar
base_local_planner: npfield_ros1/NPFieldDynamicMLP

npfield_ros1/ThetaStar:
  robot_width: 0.66            # Husky width: Theta* inflates by half of it
  preferred_clearance: 0.6     # m, ~half the footprint diagonal: paths keep this far from walls where they can
  clearance_weight: 2.0        # extra cost per metre at the inflation edge (0: plain shortest path)
  footprint_path:              # the path checked with the whole footprint, re-planned over (cell, heading) where it touches
    enabled: true
    footprint: [[-0.5, -0.33], [0.5, -0.33], [0.5, 0.33], [-0.5, 0.33]]  # Husky, arm folded (footprints.yaml)
    margin: 0.03               # m from cell squares: the MPC's wall_margin, so its safety check accepts the path
    turn_cost: 0.3             # m of path per rad of in-place turn (times 1 + the clearance cost there)
    refine: 2                  # no path on the map's cells: search again on cells 2x finer (a door centred on a cell edge)

npfield_ros1/NPFieldDynamicMLP: &npfield
  model: ""                    # empty: the shipped models/<variant>.pt
  threads: 1                   # measured (benchmarks/bench_threads.py): 2 gain <15 % quiet and triple p95 next to SLAM
  control_period: 0.1
  mpc: &npfield_mpc
    horizon: 10
    dt: 0.5
    speed: 0.4
    limits: {v_min: 0.0, v_max: 0.5, a_max: 0.5, w_max: 1.0}
    w_obstacle: 4.0
    mode: rti
    rti_iterations: 2
    qp_solver: daqp
    # s of the 0.1 s period a cycle may spend before its detour solves are left out (the
    # node's own work takes the rest): a late command is what a walker does not wait for
    cycle_budget: 0.08
npfield_ros1/NPFieldStaticMLP: *npfield
npfield_ros1/NPFieldGPT:
  <<: *npfield
  mpc:
    <<: *npfield_mpc
    # One SQP step per cycle (the classic real-time iteration): a GPT step costs three of
    # an MLP's, and a second one bought no success on the tuning sets (README, GPT speed)
    rti_iterations: 1

npfield_ros1/MPPI:
  mppi: {samples: 1000, horizon: 20, dt: 0.25, speed: 0.4, threads: 1}  # threads: as above

npfield_ros1/CIAOStar:
  ciao: {horizon: 15, dt: 0.3, speed: 0.4}
