base_global_planner: npfield_ros1/ThetaStar
base_local_planner: npfield_ros1/NPFieldDynamicMLP
npfield_ros1/ThetaStar:
  robot_width: 0.66
  preferred_clearance: 0.6
  clearance_weight: 2.0
  footprint_path:
    enabled: true
    footprint:
    - - -0.5
      - -0.33
    - - 0.5
      - -0.33
    - - 0.5
      - 0.33
    - - -0.5
      - 0.33
    margin: 0.03
    turn_cost: 0.3
    refine: 2
npfield_ros1/NPFieldDynamicMLP:
  model: models/dynamic_mlp_speed.pt
  threads: 1
  control_period: 0.1
  mpc: &id001
    horizon: 10
    dt: 0.5
    speed: 0.4
    limits: &id002
      v_min: 0.0
      v_max: 0.5
      a_max: 0.5
      w_max: 1.0
    w_obstacle: 4.0
    mode: rti
    rti_iterations: 2
    qp_solver: daqp
    cycle_budget: 0.08
npfield_ros1/NPFieldStaticMLP:
  model: ''
  threads: 1
  control_period: 0.1
  mpc: *id001
npfield_ros1/NPFieldGPT:
  model: models/gpt_speed.pt
  threads: 1
  control_period: 0.1
  mpc:
    horizon: 10
    dt: 0.5
    speed: 0.4
    limits: *id002
    w_obstacle: 4.0
    mode: rti
    rti_iterations: 1
    qp_solver: daqp
    cycle_budget: 0.08
npfield_ros1/MPPI:
  mppi:
    samples: 1000
    horizon: 20
    dt: 0.25
    speed: 0.4
    threads: 1
npfield_ros1/CIAOStar:
  ciao:
    horizon: 15
    dt: 0.3
    speed: 0.4
