# Object-state estimation (thesis 3.5, fig. 3.13): the door push with the arm end-effector, scored on the
# open-loop estimate of the door (the planner's door model integrated with the arm's estimated contact force,
# no door sensor) against the simulator's truth. The suite runs targets 0.5 and 1.5 rad.
extends: door_push_arm
description: Push the door to 1.5 rad and estimate its angle open loop from the arm's contact force
set:
  - objects.door.target=[1.5]
run:
  sim:
    criteria:
      - {name: door_estimate_error_rel, metric: estimate_error_max_rel, object: door, threshold: 0.15}
      - {name: door_angle_error, metric: object_final_error, object: door, threshold: 0.1}
      - {name: arm_ee_pushed_share, metric: contact_impulse_share, object: door, contact: ARM_EE, threshold: 0.9, at_least: true}
      - {name: base_height_min_m, metric: base_height_min, threshold: 0.3, at_least: true}
