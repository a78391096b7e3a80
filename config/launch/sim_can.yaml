# The Bullet simulator behind the CAN path, in lockstep, composed in one process (docs/can-protocol.md section 12):
#   sim -> /alma/sim/joint_encoders -> can_emulator (hil) -> STATUS frames on six user-space buses -> joint_driver
#   (backend: can, event driven on STATUS sets) -> COMMAND frames -> emulator -> /alma/sim/motor_torque -> sim
# The driver takes JointCommand from /alma/joint_command (the WBC, or `alma topic` tools); without one it damps.
#   alma launch config/launch/sim_can.yaml --duration 10
#   alma can dump user:leg_lf --decode            # same shell / ALMA_DOMAIN_ID: the same buses
processes:
  - name: sim
    components:
      - name: can_emulator
        type: can_emulator
        params: {config: ../hw/alma_c_can.yaml, mode: hil}
      - name: joint_driver
        type: joint_driver
        params:
          backend: can
          urdf: ../robot/alma_c.urdf
          can: {config: ../hw/alma_c_can.yaml, cycle: status, imu_topic: /alma/sim/imu, status_timeout_s: 0.5,
                connect_timeout_s: 20}
      - name: sim
        type: sim
        params: {world: ../worlds/alma_c_stand.yaml, mode: lockstep, lockstep_timeout_s: 0.2}
