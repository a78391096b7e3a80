# Door push with the elbow (thesis fig. 3.1 (c)): the arm is folded (upper arm pitched forward, forearm folded back
# over it), so the elbow, the end of the upper arm, is the robot's point nearest the door and the only manipulation
# contact point; the door is closer than in door_push_arm, within the elbow's reach.
extends: door_push_arm
description: Push the door to 0.3 rad with the elbow of the folded arm, legs in stance
robot:
  #        LF             RF             LH             RH            arm: SH_ROT SH_FLE EL_FLE EL_ROT WR_FLE WR_ROT
  joints: [0, 0.6, -1.2,  0, 0.6, -1.2,  0, -0.6, 1.2,  0, -0.6, 1.2,  0, 0.8, -1.8, 0, 0, 0]
set:
  - planner.contacts=[ARM_ELBOW]
  - objects.door.hinge_position=[0.62,-0.3,0.0]
  - objects.door.target=[0.3]   # the elbow reaches about 0.13 m beyond its start: 0.3 rad at 0.33 m from the hinge
run:
  sim:
    # The elbow's push is seen through the two shoulder joints only: the estimator resolves it along the panel
    # normal and the panel's Coulomb friction (docs/estimator.md). A sliding elbow meets friction of the order of
    # the push itself, so the friction's share of the torque makes the estimate as uncertain as the friction: with
    # the default panel (0.8) the estimate was 1-45 % off, with a smoother one (0.3) 8-13 %.
    door_friction: 0.3
    set:  # door_push_arm's, with the radius of the elbow sphere (4.5 cm)
      - objects.door.target_speed=0.6
      - objects.door.target_settle_time=1.0
      - objects.door.target_start_time=0.5
      - planner.weights.arm_joint_velocity=30
      - planner.weights.arm_joint=1           # door_push_arm's full-stack Q_r of the arm (its comment)
      - planner.weights.penetration=1e6
      - planner.contact_radii=[0.045]
      - objects.door.position_weight=3000
      - run.duration=7
    criteria:
      - {name: door_angle_error, metric: object_final_error, object: door, threshold: 0.1}
      - {name: door_estimate_error_rel, metric: estimate_error_max_rel, object: door, threshold: 0.15}
      - {name: elbow_pushed_share, metric: contact_impulse_share, object: door, contact: ARM_ELBOW, threshold: 0.8, at_least: true}
      - {name: base_height_min_m, metric: base_height_min, threshold: 0.3, at_least: true}
