# Initial pose: the end-effector starts outside the door frame (thesis fig. 3.3). The door is 0.2 m to the
# robot's left: the end-effector (y = 0) is beside the hinge, off the panel; the door-frame constraint (2.10)
# allows contact only on the panel, so the arm first swings left over the panel, then pushes.
extends: door_push_arm
description: Push the door to 0.5 rad with the arm end-effector starting off the panel, beside the hinge
set:
  - objects.door.hinge_position=[0.82,0.12,0.0]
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
      - objects.door.target_start_time=1.5    # time to bring the end-effector over the panel first
      - planner.weights.arm_joint_velocity=5  # (30 in door_push_arm: the arm then crept sideways for 3 s)
      - run.duration=7
    criteria:
      - {name: door_angle_error, metric: object_final_error, object: door, threshold: 0.1}
      - {name: door_estimate_error_rel, metric: estimate_error_max_rel, object: door, threshold: 0.15}
      - {name: ee_started_off_panel_m, metric: initial_edge_distance, object: door, contact: ARM_EE, threshold: -0.05}
      - {name: ee_first_contact_on_panel_m, metric: first_contact_edge_distance, object: door, contact: ARM_EE, threshold: 0.0, at_least: true}
      - {name: base_height_min_m, metric: base_height_min, threshold: 0.3, at_least: true}
