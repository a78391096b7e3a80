# Stand still for 10 s: the closed loop in Bullet holds the base at its reference (issue 6).
name: stand_still
description: ALMA C stands still for 10 s on the full stack
robot:
  urdf: config/robot/alma_c.urdf
  base_position: [0.0, 0.0, 0.0]   # z <= 0: standing height from the nominal pose
objects: []
planner:
  horizon: 1.0
  dt: 0.0166666667
  mpc_rate: 60
  gait: stance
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
