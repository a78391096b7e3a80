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
  sim:
    # On the full stack the ball starts in the simulated gripper (world `attached_to: ARM_EE`, a point-to-point
    # constraint: the arm carries its weight and inertia) and the simulator lets go of it when the robot says so:
    # the plan chooses the release (its first node with no force on the ball), the WBC lets go at 1 kHz at the
    # best instant of the measured throw within 0.05 s before it (docs/wbc.md, "Release timing"), and the planner
    # repeats the release once a plan puts no force on the ball at any node (docs/scenarios.md, "Ball throw").
    # The open-loop estimator estimates doors only: the ball's state (and the
    # robot's) is the simulator's truth. Criteria on the simulator's truth: where the ball first touches the ground
    # (the thesis shows the CIO ball on the target, fig. 3.10 (c), without a number; 0.15 m here), a release the
    # planner chose (not at the start), and the robot standing.
    estimator: ground_truth
    # A sustained throw, not a kick: in its own model the planner throws with an impulse of 40-60 N within one
    # 60 Hz node (its arm is kinematic, joint velocities jump between nodes); the real arm cannot follow it (elbow
    # and wrist at their torque limits) and the ball left 0.3 m short. With a force weight of 0.5 the planner
    # accelerates the ball with 5-9 N over 0.4 s (in its own model: landing error 0.034 m, release 0.99 s), the
    # WBC feeds the planned joint accelerations forward (first-order hold of the planned joint velocities, each
    # reached at the end of its node, where the plan predicts it: docs/wbc.md), and 3
    # iterations per update let the plan re-converge from the measured ball (docs/scenarios.md, "Ball throw").
    # The arm joint accelerations are priced too (the plan's state then carries the previous node's arm joint
    # velocities, started from the measured ones): without that term the plan put the final 10-28 N of every
    # throw beyond 1.75 m into its last two nodes, which the real arm never reached (1.8-1.9 m missed by 0.2-0.8 m).
    set:
      - planner.weights.manipulation_force=0.5
      - planner.weights.arm_joint_acceleration=0.01
      - planner.iterations_per_update=3
    params: {wbc: {joint_acceleration_feedforward: true}}
    criteria:
      - {name: landing_error_m, metric: landing_error, object: ball, threshold: 0.15}
      - {name: release_time_s, metric: release_time, object: ball, threshold: 0.05, at_least: true}
      - {name: base_height_min_m, metric: base_height_min, threshold: 0.3, at_least: true}
criteria:
  - {name: landing_error_m, metric: landing_error, object: ball, threshold: 0.1}
  - {name: release_time_s, metric: release_time, object: ball, threshold: 0.05, at_least: true}
  - {name: max_force_at_distance_n, metric: max_force_at_distance, object: ball, threshold: 0.5}
