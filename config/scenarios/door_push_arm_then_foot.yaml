# Multiple contacts with a gait switch (thesis 3.2, figs. 3.4 (a), 3.5): arm end-effector and left-front foot are
# both contact points of a door with a spring. The robot trots and the arm pushes the door open and holds it against
# the spring; at 3.5 s the gait switches to paw-up, and the planner moves the push to the lifted foot, the cheaper
# way to hold the door (the arm lets go).
extends: door_push_arm
description: Hold a spring door with the arm while trotting, then with the left-front foot after a switch to paw-up
robot:
  # the arm pitched back (SH_FLE -0.5): the end-effector starts 5 cm in front of the panel
  joints: [0, 0.6, -1.2,  0, 0.6, -1.2,  0, -0.6, 1.2,  0, -0.6, 1.2,  0, -0.5, 2.0, 0, 0.6, 0]
set:
  - planner.contacts=[ARM_EE,LF_FOOT]
  - planner.gait=trot
  - planner.gait_lead_in=0.5
  - "planner.gait_switch={time: 3.5, to: paw_up_lf}"
  - planner.paw_height=0.15
  - planner.iterations_per_update=3
  - planner.weights.manipulation_force_scale=[300,1]  # the foot's push is the cheaper one (thesis 3.2)
  - objects.door.hinge_position=[0.62,-0.15,0.0]   # the panel starts left of the right-front foot: a trot step
                                                    # there kicked the door by its hinge
  - objects.door.stiffness=5.0
  - objects.door.target=[0.3]
run:
  duration: 7.0
  sim:
    set:
      - objects.door.target_speed=0.4
      - objects.door.target_settle_time=1.0
      - objects.door.target_start_time=1.0
      - planner.weights.arm_joint_velocity=30
      - planner.weights.arm_joint=1           # door_push_arm's full-stack Q_r of the arm (its comment)
      - planner.weights.penetration=1e6
      - planner.contact_radii=[0.025,0.03]
      - planner.weights.leg_joint_velocity=3  # a sustained foot push, as in door_push_paw_up_foot
      - objects.door.position_weight=3000
      - run.duration=8
    criteria:
      - {name: door_angle_error, metric: object_final_error, object: door, threshold: 0.1}
      - {name: door_estimate_error_rel, metric: estimate_error_max_rel, object: door, threshold: 0.15}
      - {name: arm_pushes_while_trotting, metric: contact_impulse_share, object: door, contact: ARM_EE, window: [0, 3.4], threshold: 0.8, at_least: true}
      - {name: foot_pushes_in_paw_up, metric: contact_impulse_share, object: door, contact: LF_FOOT, window: [4.5, 8], threshold: 0.5, at_least: true}
      - {name: base_height_min_m, metric: base_height_min, threshold: 0.3, at_least: true}
