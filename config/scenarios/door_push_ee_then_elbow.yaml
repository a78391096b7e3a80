# Contact switch from the end-effector to the elbow, on its own (thesis 3.2, fig. 3.4 (b)): the forearm hangs
# parallel to the panel, the end-effector 1 cm nearer to it than the elbow. The end-effector opens the door; the
# elbow then takes the contact and holds the door at the target. No contact sequence is given: the planner's
# relaxed complementarity (2.11) decides. The elbow's push is the cheaper one (thesis 3.2: "if a secondary contact
# point is a lower-cost way in manipulation, the switch naturally happens"; door_push_arm_then_foot's foot is the
# cheaper one the same way); with equal weights the two share the hold about evenly.
extends: door_push_elbow
description: Push the door with end-effector and elbow; the contact moves from the end-effector to the elbow
robot:
  #        LF             RF             LH             RH            arm: SH_ROT SH_FLE EL_FLE EL_ROT WR_FLE WR_ROT
  joints: [0, 0.6, -1.2,  0, 0.6, -1.2,  0, -0.6, 1.2,  0, -0.6, 1.2,  0, 0.8, 2.286, 0, 0, 0]
  # elbow at x = 0.543 (4.5 cm sphere); the forearm chain (0.54 m) points 0.056 rad forward of straight down: the
  # end-effector (2.5 cm sphere) is 3 cm ahead of the elbow, its surface 1 cm nearer to the panel
set:
  - planner.contacts=[ARM_EE,ARM_ELBOW]
  - objects.door.stiffness=3   # a door that must be held at the target: the hold is where the switch pays off
  - planner.weights.manipulation_force_scale=[3,1]   # end-effector, elbow
run:
  sim:
    set:  # door_push_elbow's, with both radii
      - objects.door.target_speed=0.6
      - objects.door.target_settle_time=1.0
      - objects.door.target_start_time=0.5
      - planner.weights.arm_joint_velocity=10  # (30 elsewhere) the elbow reaches the panel by the shoulder, which
                                                # moves the whole arm: at 30 it crept there in 9 s (planner model)
      - planner.weights.penetration=1e6
      - planner.contact_radii=[0.025,0.045]
      - objects.door.position_weight=3000
      - run.duration=10   # the hold: the last 2 s
    criteria:
      - {name: door_angle_error, metric: object_final_error, object: door, threshold: 0.1}
      - {name: door_estimate_error_rel, metric: estimate_error_max_rel, object: door, threshold: 0.15}
      - {name: arm_ee_pushed_first_share, metric: contact_impulse_share, object: door, contact: ARM_EE, window: [0, 1.5], threshold: 0.5, at_least: true}
      - {name: elbow_holds_at_the_end_share, metric: contact_impulse_share, object: door, contact: ARM_ELBOW, window: [8, 10], threshold: 0.5, at_least: true}
      - {name: base_height_min_m, metric: base_height_min, threshold: 0.3, at_least: true}
