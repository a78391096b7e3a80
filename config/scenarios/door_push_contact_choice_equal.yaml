# Contact point choice at equal distance (thesis fig. 3.12 (c)): the candidates of
# door_push_contact_choice_elbow, with the forearm folded down so that it is parallel to the panel and the
# end-effector (2.5 cm sphere) is as far from the panel as the elbow (4.5 cm sphere), 0.3 m from the hinge as
# well. Neither is the closer one: both push. A spring door (k 3) must be held at the target; the end-effector
# opens it, the elbow comes to the panel by the shoulder during the hold and then both push (equal weights: about
# half each), so the shares are taken over the last 2 s of 10.
extends: door_push_contact_choice_elbow
description: Push the door with end-effector and elbow together, both equally far from the panel
robot:
  #        LF             RF             LH             RH            arm: SH_ROT SH_FLE EL_FLE EL_ROT WR_FLE WR_ROT
  joints: [0, 0.6, -1.2,  0, 0.6, -1.2,  0, -0.6, 1.2,  0, -0.6, 1.2,  0, 0.8, 2.305, 0, 0, 0]
  # elbow at x = 0.22 + 0.45 sin 0.8 = 0.543; the forearm chain (0.54 m) points 0.037 rad forward of straight
  # down, so the end-effector is 2 cm ahead of the elbow: both surfaces are 1.2 cm from the panel
set:
  - objects.door.stiffness=3
run:
  sim:
    set:  # door_push_three_contacts' full-stack overrides, 10 s
      - objects.door.target_speed=0.6
      - objects.door.target_settle_time=1.0
      - objects.door.target_start_time=0.5
      - planner.weights.arm_joint_velocity=10  # (30 elsewhere) the elbow reaches the panel by the shoulder, which
                                                # moves the whole arm: at 30 it crept there in 9 s (planner model)
      - planner.weights.penetration=1e6
      - planner.contact_radii=[0.025,0.045,0.03]
      - objects.door.position_weight=3000
      - run.duration=10
    criteria:
      - {name: door_angle_error, metric: object_final_error, object: door, threshold: 0.1}
      - {name: door_estimate_error_rel, metric: estimate_error_max_rel, object: door, threshold: 0.15}
      - {name: arm_ee_pushed_share, metric: contact_impulse_share, object: door, contact: ARM_EE, window: [8, 10], threshold: 0.2, at_least: true}
      - {name: elbow_pushed_share, metric: contact_impulse_share, object: door, contact: ARM_ELBOW, window: [8, 10], threshold: 0.2, at_least: true}
      - {name: base_height_min_m, metric: base_height_min, threshold: 0.3, at_least: true}
