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
criteria:
  - {name: door_angle_error, metric: object_final_error, object: door, threshold: 0.05}
  - {name: max_penetration_m, metric: max_penetration, object: door, threshold: 0.005}
  - {name: force_weighted_gap_m, metric: force_weighted_gap, object: door, threshold: 0.005}  # pushes in contact
