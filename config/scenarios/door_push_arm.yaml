# Door push with the arm end-effector (thesis 3.1, fig. 3.2). Stiffness 0 here; the suite also runs
# `--set objects.door.stiffness=5`. The planner decides when and how hard to push (relaxed complementarity, 2.11).
name: door_push_arm
description: Push a resistive door to 0.5 rad with the arm end-effector, legs in stance
robot:
  urdf: config/robot/alma_c.urdf
  base_position: [0.0, 0.0, 0.0]   # z <= 0: standing height from the pose
  base_euler_zyx: [0.0, 0.0, 0.0]
objects:
  - id: door
    kind: door
    hinge_position: [0.82, -0.3, 0.0]
    yaw: 1.5707963      # panel along +y from the hinge, its normal facing the robot
    width: 0.9
    height: 2.0
    thickness: 0.04
    mass: 8.0
    stiffness: 0.0
    damping: 2.0
    initial: [0.0]
    target: [0.5]
    position_weight: 1000
    velocity_weight: 500
planner:
  horizon: 1.0
  dt: 0.0166666667
  mpc_rate: 60
  gait: stance
  contacts: [ARM_EE]
  iterations_per_update: 1
  initial_iterations: 30
  weights:
    alpha: [0, 1, 1]
    arm_joint: 0.1
    slack: 3000
run:
  duration: 4.0
  sim:
    # On the full stack the arm is a dynamic body: a kinematic-arm plan that swings at 2-3 m/s and kicks the door
    # delivers several times the planned impulse in Bullet. So the full stack asks for a sustained push: the door
    # reference starts after 0.5 s, moves at 0.6 rad/s and settles exponentially (objects.<id>.target_speed,
    # target_settle_time, target_start_time), arm joint speeds cost more, the planner knows the
    # 2.5 cm radius of the ARM_EE sphere, and a measured contact a few mm inside the panel costs 1e6 phi^2 rather
    # than 1e9 (at 1e9 every rollout from such a state "diverged" and the line search failed for seconds).
    # docs/scenarios.md, "Status".
    set:
      - objects.door.target_speed=0.6
      - objects.door.target_settle_time=1.0   # about I / d: released on the reference, the door rests at the target
      - objects.door.target_start_time=0.5    # the arm reaches the panel before the door has to move
      - planner.weights.arm_joint_velocity=30
      # The plan starts from the measured arm, so on the full stack only Q_r holds the arm's redundant joints
      # (the WBC tracks the plan): at 0.1 a base yawed by -0.3 rad let the forearm roll 0.8 rad about its axis
      # in the push until the gripper's side, which the planner does not model, opened the door 0.2 rad too far.
      # (Not where the arm starts off the panel, door_push_ee_outside_frame and door_frame_constraint: the pull
      # to the initial pose then works against the reach; with k 3 to 0.7 rad the robot fell. Nor in the
      # planner's own model, whose door pushes fail with it.)
      - planner.weights.arm_joint=1
      - planner.weights.penetration=1e6
      - planner.contact_radii=[0.025]
      - objects.door.position_weight=3000     # holding 1.5 rad against 5 N m/rad at the arm's reach
      - run.duration=7
criteria:
  - {name: door_angle_error, metric: object_final_error, object: door, threshold: 0.05}
  - {name: max_penetration_m, metric: max_penetration, object: door, threshold: 0.005}
  - {name: max_pulling_force_n, metric: max_pulling_force, object: door, threshold: 0.5}
  - {name: peak_push_force_n, metric: peak_normal_force, object: door, threshold: 2.0, at_least: true}
  - {name: force_weighted_gap_m, metric: force_weighted_gap, object: door, threshold: 0.005}  # pushes in contact
