# ALMA C standing in front of a door (thesis ch. 3 door push). Keys: docs/sim.md.
world: {dt: 0.001, gravity: -9.81, seed: 1, solver_iterations: 5}
ground: {friction: 0.8, restitution: 0.0}
robot:
  urdf: ../robot/alma_c.urdf
  base_position: [0.0, 0.0, 0.6]
  place_on_ground: true
  initial_joints: {LF_HFE: 0.6, LF_KFE: -1.2, RF_HFE: 0.6, RF_KFE: -1.2,
                   LH_HFE: -0.6, LH_KFE: 1.2, RH_HFE: -0.6, RH_KFE: 1.2}
objects:
  # Hinge 1.1 m ahead, panel spanning y in [-0.45, 0.45] at rest, opening away from the robot.
  - {kind: door, name: door, position: [1.1, 0.45, 0.0], yaw: -1.5707963267948966, width: 0.9, height: 2.0,
     thickness: 0.04, mass: 10.0, stiffness: 5.0, damping: 2.0, coulomb: 0.5, rest_angle: 0.0, range: [-0.1, 1.6]}
sensors:
  imu: {orientation: {stddev: 0.0}, angular_velocity: {stddev: 0.002}, linear_acceleration: {stddev: 0.02}}
  encoders: {q: {stddev: 0.0001}, qd: {stddev: 0.002}, tau: {stddev: 0.05}}
