# Ball throw to a target (thesis 3.4.2, fig. 3.10). The ball starts in the gripper; with the relaxed
# complementarity the planner chooses the release time itself. The multi-phase baseline is the same file with
# `--set planner.contact_model=multi_phase --set planner.switch_time=0.1` (or 0.7).
name: ball_throw
description: Throw a ball held at the arm end-effector so that it lands on a target 1.6 m ahead
robot:
  urdf: config/robot/alma_c.urdf
  base_position: [0.0, 0.0, 0.0]
objects:
  - id: ball
    kind: ball
    mass: 0.5
    radius: 0.05
    attached_to: ARM_EE
    target: [1.6, 0.0, 0.05]
    position_weight: 0.0   # no cost on the ball's position: only on where it lands
    velocity_weight: 0.0
    landing_weight: 1000   # running cost on the ballistic landing point, from landing_time on
    landing_time: 1.0      # [s] the ball must be on its way by then (absolute: the horizon cannot postpone it)
    rest_weight: 300       # terminal landing-point weight
    release_gap: 0.03      # [m] once the hand is this far from the ball it is thrown: no force on it from then on
planner:
  horizon: 1.0
  dt: 0.0166666667
  mpc_rate: 60
  gait: stance
  contacts: [ARM_EE]
  weights:
    alpha: [0, 1, 1]
    arm_joint: 0.05
    slack: 3000
run:
  duration: 2.5
  feedback: false          # feed-forward plant input; the 60 Hz LQ gains destabilise the plant at the throw
criteria:
  - {name: landing_error_m, metric: landing_error, object: ball, threshold: 0.1}
  - {name: release_time_s, metric: release_time, object: ball, threshold: 0.05, at_least: true}
  - {name: max_force_at_distance_n, metric: max_force_at_distance, object: ball, threshold: 0.5}
