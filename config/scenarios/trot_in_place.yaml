# Trot in place for 10 s (issue 6): diagonal leg pairs swing, the base stays at its reference.
name: trot_in_place
description: ALMA C trots in place for 10 s on the full stack
robot:
  urdf: config/robot/alma_c.urdf
  base_position: [0.0, 0.0, 0.0]
objects: []
planner:
  horizon: 1.0
  dt: 0.0166666667
  mpc_rate: 60
  gait: trot
  gait_lead_in: 0.5   # stand first while the estimator converges and the robot settles, then trot
  contacts: []
  weights: {alpha: [0, 1, 0]}
run:
  duration: 10.0
  sim:
    criteria:
      - {name: base_position_error_max_m, metric: base_position_error_max, threshold: 0.05}
      - {name: foot_slip_max_m, metric: foot_slip_max, threshold: 0.02}
      - {name: base_height_min_m, metric: base_height_min, threshold: 0.3, at_least: true}
criteria: []
