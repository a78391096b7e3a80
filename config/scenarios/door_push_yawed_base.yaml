# Initial pose: the base yawed away from the door (thesis fig. 3.3). The planner's base reference keeps the yaw;
# the arm reaches the panel at an angle.
extends: door_push_arm
description: Push the door to 0.5 rad with the arm end-effector from a base yawed by 0.2 rad
robot:
  base_euler_zyx: [0.2, 0.0, 0.0]
run:
  sim:
    criteria:
      - {name: door_angle_error, metric: object_final_error, object: door, threshold: 0.1}
      - {name: door_estimate_error_rel, metric: estimate_error_max_rel, object: door, threshold: 0.15}
      - {name: arm_ee_pushed_share, metric: contact_impulse_share, object: door, contact: ARM_EE, threshold: 0.9, at_least: true}
      - {name: base_height_min_m, metric: base_height_min, threshold: 0.3, at_least: true}
