# The thesis' chapter-3 experiments on the full stack (issue 9, docs/scenarios.md "Suite"):
#   alma scenario suite [chapter3] [--fast] [--out DIR] [--readme README.md]
# Each run is `alma scenario run <scenario> --set ...`; `fast: true` runs are the subset of the default test
# command (ctest scenario_suite_fast); the whole suite is `cmake --build build --target scenario_suite`.
# The door pushes of closed_loop_door (stiffness 0 and 5 to 0.5 and 1.5 rad, sim and CAN) are not repeated in the
# fast subset.
runs:
  - {id: door_push_arm_k0, scenario: door_push_arm, experiment: "3.1, fig. 3.2: arm end-effector, k = 0"}
  - {id: door_push_arm_k5, scenario: door_push_arm, set: [objects.door.stiffness=5],
     experiment: "3.1, fig. 3.2: arm end-effector, k = 5 N m/rad"}
  - {id: door_push_yawed_base, scenario: door_push_yawed_base, fast: true, experiment: "fig. 3.3: base yawed 0.2 rad"}
  - {id: door_push_yawed_base_k3_t0.7, scenario: door_push_yawed_base,
     set: [objects.door.stiffness=3, "objects.door.target=[0.7]", "robot.base_euler_zyx=[-0.15,0,0]"],
     experiment: "fig. 3.3: yawed the other way, k = 3, 0.7 rad (not in the file)"}
  - {id: door_push_yawed_base_-0.3, scenario: door_push_yawed_base, set: ["robot.base_euler_zyx=[-0.3,0,0]"],
     experiment: "fig. 3.3: base yawed -0.3 rad (not in the file)"}
  - {id: door_push_ee_outside_frame, scenario: door_push_ee_outside_frame, fast: true,
     experiment: "fig. 3.3: end-effector starts off the panel"}
  - {id: door_push_ee_outside_frame_k3_t0.7, scenario: door_push_ee_outside_frame,
     set: [objects.door.stiffness=3, "objects.door.target=[0.7]"],
     experiment: "fig. 3.3: the same, k = 3, 0.7 rad (not in the file)"}
  - {id: door_push_far_base, scenario: door_push_far_base, fast: true,
     experiment: "fig. 3.3: base 0.4 m back, trots closer, then pushes"}
  - {id: door_push_far_base_from_-0.3_0.1, scenario: door_push_far_base, set: ["robot.base_position=[-0.3,0.1,0]"],
     experiment: "fig. 3.3: base 0.3 m back and 0.1 m left (not in the file)"}
  - {id: door_push_far_base_from_-0.5, scenario: door_push_far_base, set: ["robot.base_position=[-0.5,0,0]"],
     experiment: "fig. 3.3: base 0.5 m back, a longer trot (not in the file)"}
  - {id: door_frame_constraint, scenario: door_frame_constraint, fast: true,
     experiment: "(2.10), fig. 3.11: end-effector moves inside the frame first"}
  - {id: door_frame_constraint_y-1.1_d4, scenario: door_frame_constraint,
     set: ["objects.door.hinge_position=[0.82,-1.1,0.0]", objects.door.damping=4],
     experiment: "(2.10), fig. 3.11: door 0.05 m nearer, damping 4 (not in the file)"}
  - {id: contact_point_choice, scenario: door_push_three_contacts, fast: true,
     experiment: "fig. 3.12: end-effector, elbow or foot; the closest pushes"}
  - {id: contact_point_choice_k2_t0.8, scenario: door_push_three_contacts,
     set: [objects.door.stiffness=2, "objects.door.target=[0.8]"],
     experiment: "fig. 3.12: the same, k = 2, 0.8 rad (not in the file)"}
  - {id: contact_point_choice_elbow, scenario: door_push_contact_choice_elbow,
     experiment: "fig. 3.12 (b): the same three candidates, arm folded: the elbow is closest and pushes"}
  - {id: contact_point_choice_elbow_d4_t0.25, scenario: door_push_contact_choice_elbow,
     set: [objects.door.damping=4, "objects.door.target=[0.25]"],
     experiment: "fig. 3.12 (b): the same, d = 4, 0.25 rad (not in the file)"}
  - {id: contact_point_choice_equal, scenario: door_push_contact_choice_equal,
     experiment: "fig. 3.12 (c): end-effector and elbow equally far: both push (in the hold)"}
  - {id: contact_point_choice_equal_k4_t0.25, scenario: door_push_contact_choice_equal,
     set: [objects.door.stiffness=4, "objects.door.target=[0.25]"],
     experiment: "fig. 3.12 (c): the same, k = 4, 0.25 rad (not in the file)"}
  - {id: contact_point_choice_equal_k2_d3, scenario: door_push_contact_choice_equal,
     set: [objects.door.stiffness=2, objects.door.damping=3],
     experiment: "fig. 3.12 (c): the same, k = 2, d = 3 (not in the file)"}
  - {id: door_push_ee_then_elbow, scenario: door_push_ee_then_elbow,
     experiment: "3.2, fig. 3.4 (b): forearm parallel to the panel; the end-effector opens, the elbow holds"}
  - {id: door_push_ee_then_elbow_k2_d3, scenario: door_push_ee_then_elbow,
     set: [objects.door.stiffness=2, objects.door.damping=3],
     experiment: "3.2, fig. 3.4 (b): the same, k = 2, d = 3 (not in the file)"}
  - {id: door_push_ee_then_elbow_k5_t0.35, scenario: door_push_ee_then_elbow,
     set: [objects.door.stiffness=5, "objects.door.target=[0.35]"],
     experiment: "3.2, fig. 3.4 (b): the same, k = 5, 0.35 rad (not in the file)"}
  - {id: door_push_paw_up_foot, scenario: door_push_paw_up_foot, fast: true,
     experiment: "fig. 3.1 (b), 3.7 (d)-(f): left-front foot in paw-up"}
  - {id: door_push_paw_up_foot_k3_d2_t0.4, scenario: door_push_paw_up_foot,
     set: [objects.door.stiffness=3, objects.door.damping=2, "objects.door.target=[0.4]"],
     experiment: "the same, k = 3, d = 2, 0.4 rad (not in the file)"}
  - {id: door_push_elbow, scenario: door_push_elbow, experiment: "fig. 3.1 (c): elbow of the folded arm"}
  - {id: door_push_elbow_k5, scenario: door_push_elbow, set: [objects.door.stiffness=5],
     experiment: "fig. 3.1 (c): the elbow holds a spring door, k = 5 N m/rad (not in the file)"}
  - {id: door_push_elbow_k3_d3_t0.25, scenario: door_push_elbow,
     set: [objects.door.stiffness=3, objects.door.damping=3, "objects.door.target=[0.25]"],
     experiment: "the same, k = 3, d = 3, 0.25 rad (not in the file)"}
  - {id: door_push_arm_then_foot, scenario: door_push_arm_then_foot, fast: true,
     experiment: "3.2, figs. 3.4 (a), 3.5: arm while trotting, foot after the switch to paw-up"}
  - {id: door_push_arm_then_foot_k3_t0.35, scenario: door_push_arm_then_foot,
     set: [objects.door.stiffness=3, "objects.door.target=[0.35]"],
     experiment: "the same, k = 3, 0.35 rad (not in the file)"}
  - {id: door_push_foot_trotting, scenario: door_push_foot_trotting,
     experiment: "figs. 3.6, 3.7 (a)-(c): left-front foot while trotting"}
  - {id: door_state_estimation_t0.5, scenario: door_state_estimation, set: ["objects.door.target=[0.5]"],
     experiment: "3.5, fig. 3.13: open-loop estimate, 0.5 rad"}
  - {id: door_state_estimation_t1.5, scenario: door_state_estimation, experiment: "3.5, fig. 3.13: open-loop estimate, 1.5 rad"}
  - {id: door_state_estimation_d4_t1.0, scenario: door_state_estimation,
     set: [objects.door.damping=4, objects.door.stiffness=2, "objects.door.target=[1.0]"],
     experiment: "3.5: damping 4, k = 2, 1.0 rad (not in the file)"}
  - {id: two_doors_arm_foot, scenario: two_doors_arm_foot, fast: true, experiment: "3.3, fig. 3.8: two doors, arm and foot"}
  - {id: two_doors_arm_foot_t0.3_k3, scenario: two_doors_arm_foot,
     set: ["objects.door1.target=[0.3]", objects.door2.stiffness=3],
     experiment: "3.3: door 1 to 0.3 rad, door 2 k = 3 (not in the file)"}
  - {id: stand_still, scenario: stand_still, experiment: "locomotion: stand 10 s"}
  - {id: trot_in_place, scenario: trot_in_place, experiment: "locomotion: trot in place 10 s"}
  - {id: walk_forward, scenario: walk_forward, experiment: "locomotion: trot 1 m forward"}
  - {id: ball_throw, scenario: ball_throw, fast: true,
     experiment: "3.4.2, fig. 3.10 (c): CIO chooses the release; the simulator holds the ball until the planner lets go"}
  - {id: ball_throw_multi_phase_0.1, scenario: ball_throw_multi_phase, set: [planner.switch_time=0.1],
     experiment: "3.4.2, fig. 3.10 (a): multi-phase baseline, switch at 0.1 s (the thesis: far from the target)"}
  - {id: ball_throw_multi_phase_0.7, scenario: ball_throw_multi_phase, set: [planner.switch_time=0.7],
     experiment: "3.4.2, fig. 3.10 (b): multi-phase baseline, switch at 0.7 s (the thesis: far from the target)"}
  - {id: ball_throw_target_1.6_0.2, scenario: ball_throw, set: ["objects.ball.target=[1.6,0.2,0.05]"],
     experiment: "3.4.2: CIO, target 0.2 m to the side (not in the file)"}
  - {id: ball_throw_mass_0.3, scenario: ball_throw, set: [objects.ball.mass=0.3],
     experiment: "3.4.2: CIO, a 0.3 kg ball (not in the file)"}
  - {id: ball_throw_target_1.3, scenario: ball_throw, set: ["objects.ball.target=[1.3,0,0.05]"],
     experiment: "3.4.2: CIO, a nearer target (not in the file)"}
  - {id: ball_throw_target_1.75, scenario: ball_throw, set: ["objects.ball.target=[1.75,0,0.05]"],
     experiment: "3.4.2: CIO, a farther target (not in the file)"}
  - {id: ball_throw_target_1.9, scenario: ball_throw, set: ["objects.ball.target=[1.9,0,0.05]"],
     experiment: "3.4.2: CIO, a target beyond the throw's range without the arm acceleration cost (not in the file)"}
  - {id: ball_throw_target_1.4_0.3, scenario: ball_throw, set: ["objects.ball.target=[1.4,0.3,0.05]"],
     experiment: "3.4.2: CIO, a nearer target 0.3 m to the side (not in the file)"}
  - {id: ball_throw_mass_0.7, scenario: ball_throw, set: [objects.ball.mass=0.7],
     experiment: "3.4.2: CIO, a 0.7 kg ball (not in the file)"}
