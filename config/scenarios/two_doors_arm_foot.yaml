# Two doors, arm end-effector and left-front foot as manipulation points (thesis 3.3, fig. 3.8, (2.18)).
# n_obj = 2, n_mp = 2, n_cio = 4: nx = 34, nu = 50. Used by `alma bench mpc` case (c).
# Door 1 (tall, behind) is in the arm's reach when open to its target; door 2 (low, in front) is pushed by the LF
# foot in paw-up. The arm reaches door 1 over door 2: no-penetration holds on a panel, not beyond its edges.
name: two_doors_arm_foot
description: Push two doors to their targets with the arm end-effector and the left-front foot
robot:
  urdf: config/robot/alma_c.urdf
  base_position: [0.0, 0.0, 0.0]
objects:
  - id: door1
    kind: door
    hinge_position: [0.76, -0.45, 0.0]
    yaw: 1.5707963
    width: 0.6
    height: 2.0
    mass: 6.0
    stiffness: 5.0
    damping: 2.0
    target: [0.4]
    position_weight: 1000
    velocity_weight: 500
  - id: door2
    kind: door
    hinge_position: [0.70, 0.05, 0.0]
    yaw: 1.5707963
    width: 0.5
    height: 0.6
    mass: 3.0
    stiffness: 2.0
    damping: 1.0
    target: [0.3]
    position_weight: 1000
    velocity_weight: 500
planner:
  horizon: 1.0
  dt: 0.0166666667
  mpc_rate: 60
  gait: paw_up_lf
  gait_lead_in: 0.5        # stand on four feet first: time to move the CoM over the three-foot support
  paw_height: 0.15         # the lifted LF foot is raised to 15 cm (door 2's panel spans 0 to 0.6 m)
  contacts: [ARM_EE, LF_FOOT]
  iterations_per_update: 3
  # manipulation_force: force is not free, so the planner pushes where the lever arm is long (not by the hinge)
  weights: {alpha: [0, 1, 1], arm_joint: 0.1, slack: 3000, manipulation_force: 0.1}
run:
  duration: 4.0
  sim:
    # The full stack (docs/scenarios.md, "Status"): four feet for 1.5 s while the robot settles (the first plan from
    # a robot still settling onto its feet with a paw-up ahead diverged); sustained pushes on ramped references
    # (the arm's as in door_push_arm, the lifted leg's as in door_push_paw_up_foot) from 2 s on.
    set:
      - planner.gait_lead_in=1.5
      - objects.door1.target_speed=0.4
      - objects.door1.target_settle_time=1.0
      - objects.door1.target_start_time=2.0
      - objects.door2.target_speed=0.4
      - objects.door2.target_settle_time=1.0
      - objects.door2.target_start_time=2.0
      - objects.door1.position_weight=3000
      - planner.weights.arm_joint_velocity=30
      - planner.weights.leg_joint_velocity=3
      - planner.weights.penetration=1e6
      - planner.contact_radii=[0.025,0.03]
      - run.duration=7
    criteria:
      - {name: door1_angle_error, metric: object_final_error, object: door1, threshold: 0.1}
      - {name: door2_angle_error, metric: object_final_error, object: door2, threshold: 0.1}
      - {name: door1_estimate_error_rel, metric: estimate_error_max_rel, object: door1, threshold: 0.15}
      - {name: door2_estimate_error_rel, metric: estimate_error_max_rel, object: door2, threshold: 0.15}
      - {name: arm_pushes_door1_share, metric: contact_impulse_share, object: door1, contact: ARM_EE, threshold: 0.8, at_least: true}
      - {name: foot_pushes_door2_share, metric: contact_impulse_share, object: door2, contact: LF_FOOT, threshold: 0.8, at_least: true}
      - {name: base_height_min_m, metric: base_height_min, threshold: 0.3, at_least: true}
criteria:
  - {name: door1_angle_error, metric: object_final_error, object: door1, threshold: 0.05}
  - {name: door2_angle_error, metric: object_final_error, object: door2, threshold: 0.05}
  - {name: door1_force_weighted_gap_m, metric: force_weighted_gap, object: door1, threshold: 0.005}
  - {name: door2_force_weighted_gap_m, metric: force_weighted_gap, object: door2, threshold: 0.005}
