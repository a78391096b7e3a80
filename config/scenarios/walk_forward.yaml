# Walk forward 1 m with a trot (issue 6): the base target is 1 m ahead.
name: walk_forward
description: ALMA C trots 1 m forward on the full stack
robot:
  urdf: config/robot/alma_c.urdf
  base_position: [0.0, 0.0, 0.0]
  base_target_position: [1.0, 0.0, 0.0]
  base_target_speed: 0.25     # the reference walks there at 0.25 m/s (a velocity command), not a 1 m step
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
  duration: 8.0
  sim:
    criteria:
      - {name: goal_distance_m, metric: goal_distance, threshold: 0.1}
      - {name: foot_slip_max_m, metric: foot_slip_max, threshold: 0.02}
      - {name: base_height_min_m, metric: base_height_min, threshold: 0.3, at_least: true}
criteria: []
