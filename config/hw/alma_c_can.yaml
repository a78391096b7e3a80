# ALMA C actuators on classic CAN at 1 Mbit/s (docs/can-protocol.md): one bus per leg and two for the arm,
# three actuators per bus, so that a 1 kHz cycle (one COMMAND and one STATUS per actuator) stays below 80 % load
# even with worst-case bit stuffing (`alma bench can --json`). Node ids are per bus; the fixed-point ranges
# (q_min/q_max, qd_max, kp_max, kd_max, tau_max) are the actuator's and must cover the URDF limits and the gains
# the controllers send. On the robot the interfaces are socketcan:can0..can5; here and in CI the user-space bus.
cycle_hz: 1000
buses:
  - name: leg_lf
    interface: user:leg_lf
    bitrate: 1000000
    actuators:
      - {joint: LF_HAA, node: 1, q_min: -12.5, q_max: 12.5, qd_max: 20, kp_max: 1000, kd_max: 50, tau_max: 100, inertia: 0.05, damping: 0.1}
      - {joint: LF_HFE, node: 2, q_min: -12.5, q_max: 12.5, qd_max: 20, kp_max: 1000, kd_max: 50, tau_max: 100, inertia: 0.05, damping: 0.1}
      - {joint: LF_KFE, node: 3, q_min: -12.5, q_max: 12.5, qd_max: 20, kp_max: 1000, kd_max: 50, tau_max: 100, inertia: 0.05, damping: 0.1}
  - name: leg_rf
    interface: user:leg_rf
    bitrate: 1000000
    actuators:
      - {joint: RF_HAA, node: 1, q_min: -12.5, q_max: 12.5, qd_max: 20, kp_max: 1000, kd_max: 50, tau_max: 100, inertia: 0.05, damping: 0.1}
      - {joint: RF_HFE, node: 2, q_min: -12.5, q_max: 12.5, qd_max: 20, kp_max: 1000, kd_max: 50, tau_max: 100, inertia: 0.05, damping: 0.1}
      - {joint: RF_KFE, node: 3, q_min: -12.5, q_max: 12.5, qd_max: 20, kp_max: 1000, kd_max: 50, tau_max: 100, inertia: 0.05, damping: 0.1}
  - name: leg_lh
    interface: user:leg_lh
    bitrate: 1000000
    actuators:
      - {joint: LH_HAA, node: 1, q_min: -12.5, q_max: 12.5, qd_max: 20, kp_max: 1000, kd_max: 50, tau_max: 100, inertia: 0.05, damping: 0.1}
      - {joint: LH_HFE, node: 2, q_min: -12.5, q_max: 12.5, qd_max: 20, kp_max: 1000, kd_max: 50, tau_max: 100, inertia: 0.05, damping: 0.1}
      - {joint: LH_KFE, node: 3, q_min: -12.5, q_max: 12.5, qd_max: 20, kp_max: 1000, kd_max: 50, tau_max: 100, inertia: 0.05, damping: 0.1}
  - name: leg_rh
    interface: user:leg_rh
    bitrate: 1000000
    actuators:
      - {joint: RH_HAA, node: 1, q_min: -12.5, q_max: 12.5, qd_max: 20, kp_max: 1000, kd_max: 50, tau_max: 100, inertia: 0.05, damping: 0.1}
      - {joint: RH_HFE, node: 2, q_min: -12.5, q_max: 12.5, qd_max: 20, kp_max: 1000, kd_max: 50, tau_max: 100, inertia: 0.05, damping: 0.1}
      - {joint: RH_KFE, node: 3, q_min: -12.5, q_max: 12.5, qd_max: 20, kp_max: 1000, kd_max: 50, tau_max: 100, inertia: 0.05, damping: 0.1}
  - name: arm_shoulder
    interface: user:arm_shoulder
    bitrate: 1000000
    actuators:
      - {joint: ARM_SH_ROT, node: 1, q_min: -12.5, q_max: 12.5, qd_max: 10, kp_max: 1000, kd_max: 50, tau_max: 100, inertia: 0.05, damping: 0.05}
      - {joint: ARM_SH_FLE, node: 2, q_min: -12.5, q_max: 12.5, qd_max: 10, kp_max: 1000, kd_max: 50, tau_max: 100, inertia: 0.05, damping: 0.05}
      - {joint: ARM_EL_FLE, node: 3, q_min: -12.5, q_max: 12.5, qd_max: 10, kp_max: 500, kd_max: 25, tau_max: 50, inertia: 0.02, damping: 0.05}
  - name: arm_wrist
    interface: user:arm_wrist
    bitrate: 1000000
    actuators:
      - {joint: ARM_EL_ROT, node: 1, q_min: -12.5, q_max: 12.5, qd_max: 12, kp_max: 200, kd_max: 5, tau_max: 25, inertia: 0.005, damping: 0.05}
      - {joint: ARM_WR_FLE, node: 2, q_min: -12.5, q_max: 12.5, qd_max: 12, kp_max: 200, kd_max: 5, tau_max: 12.5, inertia: 0.002, damping: 0.05}
      - {joint: ARM_WR_ROT, node: 3, q_min: -12.5, q_max: 12.5, qd_max: 12, kp_max: 200, kd_max: 5, tau_max: 12.5, inertia: 0.002, damping: 0.05}
