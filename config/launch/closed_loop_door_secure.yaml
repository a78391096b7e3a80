# config/launch/closed_loop_door.yaml with DDS Security identities (docs/security.md): the simulator process runs
# as `joint_driver` (the only identity that may publish JointState; it reads JointCommand), the control process as
# `wbc` (the only one that may publish JointCommand; it reads JointState and the operator's TaskReference).
#   alma security init --out /etc/alma/security
#   ALMA_SECURITY_DIR=/etc/alma/security alma launch config/launch/closed_loop_door_secure.yaml
# (or add `transport: {security: {dir: /etc/alma/security}}` here). Test: tests/security/closed_loop_secure_test.sh.
processes:
  - name: sim
    identity: joint_driver
    components:
      - name: sim
        type: sim
        params: {world: ../worlds/alma_c_door_push.yaml, mode: lockstep, lockstep_participants: [control],
                 lockstep_periods: [1], lockstep_timeout_s: 5.0}
      # command_qos (here and on the WBC): JointCommand reliable and acknowledged before the control process
      # answers a step, so the driver has step k's command before step k + 1 (docs/runtime.md, "Simulation clock").
      - {name: joint_driver, type: joint_driver,
         params: {backend: sim, urdf: ../robot/alma_c.urdf, command_qos: lockstep_command}}
  - name: control
    identity: wbc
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
