# Door-frame constraint (thesis (2.10), fig. 3.11): contact is only allowed on the panel. The end-effector starts
# beyond the panel's free edge (the door is 0.25 m to the robot's right); the planner moves it inside the frame
# before it touches, and pushes on the panel, not past its edge.
extends: door_push_arm
description: The end-effector starts beyond the free edge and moves inside the door frame before contact
set:
  - objects.door.hinge_position=[0.82,-1.15,0.0]
run:
  sim:
    # door_push_arm's full-stack overrides with the door's position weight at 1000 (3000 sent the arm away from
    # a panel beside it) and a door-frame margin
    set:
      - objects.door.target_speed=0.6
      - objects.door.target_settle_time=1.0
      - planner.weights.penetration=1e6
      - planner.contact_radii=[0.025]
      - objects.door.frame_margin=0.2         # push at least 20 cm from the hinge and the free edge (2.10)
      - objects.door.target_start_time=0.5
      - planner.weights.arm_joint_velocity=30
      - run.duration=7
    criteria:
      - {name: door_angle_error, metric: object_final_error, object: door, threshold: 0.1}
      - {name: door_estimate_error_rel, metric: estimate_error_max_rel, object: door, threshold: 0.15}
      - {name: ee_started_off_panel_m, metric: initial_edge_distance, object: door, contact: ARM_EE, threshold: -0.05}
      - {name: ee_first_contact_inside_frame_m, metric: first_contact_edge_distance, object: door, contact: ARM_EE, threshold: 0.02, at_least: true}
      - {name: base_height_min_m, metric: base_height_min, threshold: 0.3, at_least: true}
