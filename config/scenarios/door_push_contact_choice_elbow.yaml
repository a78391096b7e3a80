# Contact point choice (thesis fig. 3.12 (b)): the three candidates of door_push_three_contacts (arm end-effector,
# elbow, left-front foot) with the arm folded as in door_push_elbow, and the door at the elbow's reach. Now the
# elbow is the candidate nearest the panel (7 cm; the end-effector is 0.5 m behind it, the foot 0.2 m below the
# panel's reach of a stance foot), and the planner lets it push.
extends: door_push_three_contacts
description: Push the door with whichever of end-effector, elbow and left-front foot is closest; here the elbow
robot:
  #        LF             RF             LH             RH            arm: SH_ROT SH_FLE EL_FLE EL_ROT WR_FLE WR_ROT
  joints: [0, 0.6, -1.2,  0, 0.6, -1.2,  0, -0.6, 1.2,  0, -0.6, 1.2,  0, 0.8, -1.8, 0, 0, 0]
set:  # door_push_elbow's door
  - objects.door.hinge_position=[0.62,-0.3,0.0]
  - objects.door.stiffness=0
  - objects.door.target=[0.3]   # within the elbow's reach
run:
  sim:
    door_friction: 0.3   # door_push_elbow's panel: the elbow's push is seen through two shoulder joints only
    criteria:
      - {name: door_angle_error, metric: object_final_error, object: door, threshold: 0.1}
      - {name: door_estimate_error_rel, metric: estimate_error_max_rel, object: door, threshold: 0.15}
      - {name: elbow_pushed_share, metric: contact_impulse_share, object: door, contact: ARM_ELBOW, threshold: 0.8, at_least: true}
      - {name: base_height_min_m, metric: base_height_min, threshold: 0.3, at_least: true}
