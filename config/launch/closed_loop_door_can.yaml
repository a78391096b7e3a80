# closed_loop_door.yaml over the CAN path (docs/can-protocol.md section 12): simulator + actuator emulator (hil) +
# joint driver (backend: can, event driven on STATUS sets) | estimator + planner + WBC, in lockstep. The same
# stack, scenario and world; the JointCommands cross six user-space CAN buses as impedance frames and the emulated
# actuators apply them to Bullet.
#   alma launch config/launch/closed_loop_door_can.yaml            # two processes
#   alma launch config/launch/closed_loop_door_can.yaml --composed # one process (deterministic)
# The control process runs on the simulation clock (clock: sim) and answers every simulator step under its name
# ("control", listed in lockstep_participants), so the simulator waits for estimator, planner and WBC.
# Door push with the arm end-effector (thesis 3.1, fig. 3.2): planner scenario door_push_arm, the same door in the
# world file. Relative paths resolve against the current directory, then this file's directory.
processes:
  - name: sim
    components:
      - name: sim
        type: sim
        params: {world: ../worlds/alma_c_door_push.yaml, mode: lockstep, lockstep_participants: [control],
                 lockstep_periods: [1], lockstep_timeout_s: 5.0}
      - {name: can_emulator, type: can_emulator, params: {config: ../hw/alma_c_can.yaml, mode: hil}}
      - name: joint_driver
        type: joint_driver
        params:
          backend: can
          urdf: ../robot/alma_c.urdf
          command_qos: lockstep_command  # as the WBC's (docs/runtime.md, "Simulation clock")
          can: {config: ../hw/alma_c_can.yaml, cycle: status, imu_topic: /alma/sim/imu, status_timeout_s: 0.5,
                connect_timeout_s: 20}
  - name: control
    components:
      - name: estimator
        type: estimator
        clock: sim
        params: {rate_hz: 1000, urdf: ../robot/alma_c.urdf, world: ../worlds/alma_c_door_push.yaml,
                 door.enabled: true}
      - name: planner
        type: planner
        clock: sim
        params: {scenario: ../scenarios/door_push_arm.yaml}
      - name: wbc
        type: wbc
        clock: sim
        params: {rate_hz: 500, urdf: ../robot/alma_c.urdf, manipulation_frames: [ARM_EE], object_dofs: [1],
                 command_qos: lockstep_command}
