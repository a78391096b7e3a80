# ALMA C standing with a 0.5 kg ball held in the gripper (docs/sim.md, "Grasp"): the ball stays at ARM_EE until a
# release command arrives on /alma/grasp_command (Grasp, state RELEASED, name "ball"), e.g. from the planner of
# `alma scenario run ball_throw`, which generates a world like this one.
world: {dt: 0.001, seed: 1}
ground: {friction: 0.8}
robot:
  urdf: ../robot/alma_c.urdf
  base_position: [0.0, 0.0, 0.6]
  place_on_ground: true
  initial_joints: {LF_HFE: 0.6, LF_KFE: -1.2, RF_HFE: 0.6, RF_KFE: -1.2,
                   LH_HFE: -0.6, LH_KFE: 1.2, RH_HFE: -0.6, RH_KFE: 1.2}
objects:
  - {kind: ball, name: ball, radius: 0.05, mass: 0.5, attached_to: ARM_EE}
