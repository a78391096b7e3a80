# ALMA C in front of the door of config/scenarios/door_push_arm.yaml, for the closed loop in Bullet
# (config/launch/closed_loop_door.yaml, thesis 3.1). Keys: docs/sim.md.
# The door is the planner's door: same hinge, yaw, size and dynamics. The simulator measures the angle about +z,
# the planner about -z (R_IO = Rz(yaw - theta)), so the planner's opening angle theta is -theta_sim here and the
# range is mirrored; the estimator maps between them (docs/estimator.md).
world: {dt: 0.001, gravity: -9.81, seed: 1, solver_iterations: 5}
ground: {friction: 0.8, restitution: 0.0}
robot:
  urdf: ../robot/alma_c.urdf
  base_position: [0.0, 0.0, 0.6]
  place_on_ground: true
  # The planner's nominal standing pose (DefaultStandingPose): legs, and the arm forward.
  initial_joints: {LF_HFE: 0.6, LF_KFE: -1.2, RF_HFE: 0.6, RF_KFE: -1.2,
                   LH_HFE: -0.6, LH_KFE: 1.2, RH_HFE: -0.6, RH_KFE: 1.2,
                   ARM_SH_FLE: 0.0, ARM_EL_FLE: 2.0, ARM_WR_FLE: 0.6}
objects:
  - {kind: door, name: door, position: [0.82, -0.3, 0.0], yaw: 1.5707963, width: 0.9, height: 2.0,
     thickness: 0.04, mass: 8.0, stiffness: 0.0, damping: 2.0, coulomb: 0.0, rest_angle: 0.0, range: [-1.7, 0.1]}
sensors:
  imu: {orientation: {stddev: 0.0}, angular_velocity: {stddev: 0.002}, linear_acceleration: {stddev: 0.02}}
  encoders: {q: {stddev: 0.0001}, qd: {stddev: 0.002}, tau: {stddev: 0.05}}
