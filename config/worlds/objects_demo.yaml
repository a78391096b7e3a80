# ALMA C with two doors, a ball and a box (dual-door and ball-throw scenes of thesis ch. 3).
world: {dt: 0.001, seed: 2}
ground: {friction: 0.8}
robot:
  urdf: ../robot/alma_c.urdf
  base_position: [0.0, 0.0, 0.6]
  place_on_ground: true
  initial_joints: {LF_HFE: 0.6, LF_KFE: -1.2, RF_HFE: 0.6, RF_KFE: -1.2,
                   LH_HFE: -0.6, LH_KFE: 1.2, RH_HFE: -0.6, RH_KFE: 1.2}
objects:
  - {kind: door, name: door_left, position: [1.2, 1.0, 0.0], yaw: -1.5707963267948966, width: 0.8, mass: 8.0,
     stiffness: 0.0, damping: 1.0, coulomb: 0.3, range: [-0.1, 1.6]}
  - {kind: door, name: door_right, position: [1.2, -0.2, 0.0], yaw: -1.5707963267948966, width: 0.8, mass: 8.0,
     stiffness: 5.0, damping: 1.0, coulomb: 0.3, range: [-0.1, 1.6]}
  - {kind: ball, name: ball, radius: 0.1, mass: 0.45, restitution: 0.6, friction: 0.5, position: [0.6, 0.5, 0.1]}
  - {kind: box, name: box, size: [0.3, 0.3, 0.3], mass: 3.0, friction: 0.6, position: [0.7, -0.6, 0.15]}
