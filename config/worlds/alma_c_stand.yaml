# ALMA C alone on flat ground, no sensor noise.
world: {dt: 0.001, seed: 1}
ground: {friction: 0.8}
robot:
  urdf: ../robot/alma_c.urdf
  base_position: [0.0, 0.0, 0.6]
  place_on_ground: true
  initial_joints: {LF_HFE: 0.6, LF_KFE: -1.2, RF_HFE: 0.6, RF_KFE: -1.2,
                   LH_HFE: -0.6, LH_KFE: 1.2, RH_HFE: -0.6, RH_KFE: 1.2}
