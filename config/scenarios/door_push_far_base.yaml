# Initial pose: the base 0.4 m farther from the door (thesis fig. 3.3 (a)). The base reference walks to the usual
# pushing spot at 0.2 m/s; the robot trots there, switches to a four-foot stance and pushes with the arm.
extends: door_push_arm
description: Trot 0.4 m towards the door, stand, and push it to 0.5 rad with the arm end-effector
robot:
  base_position: [-0.4, 0.0, 0.0]
  base_target_position: [0.0, 0.0, 0.0]
  base_target_speed: 0.2
set:  # a ramped door reference in the planner's model too: a step target made it push while trotting
  - objects.door.target_speed=0.6
  - objects.door.target_settle_time=1.0
  - objects.door.target_start_time=3.5    # once the robot stands at the pushing spot
planner:
  gait: trot
  gait_lead_in: 0.5
  gait_switch: {time: 3.3, to: stance}
run:
  duration: 7.0
  sim:
    set:
      - planner.weights.arm_joint_velocity=30
      - planner.weights.arm_joint=1           # door_push_arm's full-stack Q_r of the arm (its comment)
      - planner.weights.penetration=1e6
      - planner.contact_radii=[0.025]
      - objects.door.position_weight=3000
      - run.duration=9
    criteria:
      - {name: door_angle_error, metric: object_final_error, object: door, threshold: 0.1}
      - {name: door_estimate_error_rel, metric: estimate_error_max_rel, object: door, threshold: 0.15}
      - {name: arm_ee_pushed_share, metric: contact_impulse_share, object: door, contact: ARM_EE, threshold: 0.9, at_least: true}
      - {name: arm_ee_first_push_s, metric: first_contact_time, object: door, contact: ARM_EE, threshold: 2.0, at_least: true}
      - {name: base_height_min_m, metric: base_height_min, threshold: 0.3, at_least: true}
