# Door push with the left-front foot in paw-up (thesis fig. 3.1 (b), fig. 3.7 (d)-(f)): the robot stands on three
# legs and pushes a low door with a spring (0.6 m, under the arm) with its lifted left-front foot, then holds it.
extends: door_push_arm
description: Push a low door to 0.3 rad with the left-front foot in paw-up
set:
  - planner.contacts=[LF_FOOT]
  - planner.gait=paw_up_lf
  - planner.gait_lead_in=1.5        # four feet first: the robot settles and moves its CoM over the other three
  - planner.paw_height=0.15
  - planner.iterations_per_update=3
  - planner.weights.arm_joint=1      # keep the arm near its pose (it wandered over the back to balance)
  - objects.door.hinge_position=[0.62,-0.05,0.0]
  - objects.door.width=0.6
  - objects.door.height=0.6
  - objects.door.mass=3.0
  - objects.door.damping=1.0
  - objects.door.stiffness=2.0        # a door with a spring (fig. 3.7 (d)-(f)): the foot holds it at the target
  - objects.door.target=[0.3]
run:
  sim:
    set:
      - objects.door.target_speed=0.4
      - objects.door.target_settle_time=1.0
      - objects.door.target_start_time=2.0   # after the lift
      - planner.weights.penetration=1e6
      - planner.contact_radii=[0.03]          # the foot sphere
      - planner.weights.leg_joint_velocity=3  # (0.1) a sustained push, not a kick: the leg's force estimate
                                              # lags a kick (the open-loop estimate was 17-26 % off)
      - run.duration=7
    criteria:
      - {name: door_angle_error, metric: object_final_error, object: door, threshold: 0.1}
      - {name: door_estimate_error_rel, metric: estimate_error_max_rel, object: door, threshold: 0.15}
      - {name: lf_foot_pushed_share, metric: contact_impulse_share, object: door, contact: LF_FOOT, threshold: 0.8, at_least: true}
      - {name: base_height_min_m, metric: base_height_min, threshold: 0.3, at_least: true}
