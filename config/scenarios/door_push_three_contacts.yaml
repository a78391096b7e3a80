# One door, three candidate contact points: arm end-effector, elbow and left-front foot (thesis 2.3.1, fig. 2.3).
# n_mp = 3, n_cio = 3. The planner chooses which limb pushes (CIO); used by `alma bench mpc` case (b).
name: door_push_three_contacts
description: Push a door with the arm end-effector, the elbow or the left-front foot, whichever the planner picks
robot:
  urdf: config/robot/alma_c.urdf
  base_position: [0.0, 0.0, 0.0]
objects:
  - id: door
    kind: door
    hinge_position: [0.82, -0.3, 0.0]
    yaw: 1.5707963
    width: 0.9
    height: 2.0
    mass: 8.0
    stiffness: 5.0
    damping: 2.0
    target: [0.5]
    position_weight: 1000
    velocity_weight: 50
planner:
  horizon: 1.0
  dt: 0.0166666667
  mpc_rate: 60
  gait: stance
  contacts: [ARM_EE, ARM_ELBOW, LF_FOOT]
  weights: {alpha: [0, 1, 1], arm_joint: 0.1}
run:
  duration: 4.0
  sim:
    # door_push_arm's sustained push on the full stack (docs/scenarios.md, "Status"); radii of the ARM_EE sphere,
    # the elbow's link and the foot sphere
    set:
      - objects.door.target_speed=0.6
      - objects.door.target_settle_time=1.0
      - objects.door.target_start_time=0.5
      - planner.weights.arm_joint_velocity=30
      - planner.weights.penetration=1e6
      - planner.contact_radii=[0.025,0.045,0.03]
      - objects.door.position_weight=3000
      - run.duration=7
    criteria:
      - {name: door_angle_error, metric: object_final_error, object: door, threshold: 0.1}
      - {name: door_estimate_error_rel, metric: estimate_error_max_rel, object: door, threshold: 0.15}
      # contact point choice (fig. 3.12): the end-effector is the closest candidate and makes the push
      - {name: arm_ee_pushed_share, metric: contact_impulse_share, object: door, contact: ARM_EE, threshold: 0.8, at_least: true}
      - {name: base_height_min_m, metric: base_height_min, threshold: 0.3, at_least: true}
criteria:
  - {name: door_angle_error, metric: object_final_error, object: door, threshold: 0.05}
  - {name: max_penetration_m, metric: max_penetration, object: door, threshold: 0.005}
  - {name: force_weighted_gap_m, metric: force_weighted_gap, object: door, threshold: 0.005}  # pushes in contact
