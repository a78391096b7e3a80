#pragma once
// Named QoS profiles, in the spirit of ROS 2's presets (rmw_qos_profile_sensor_data, ...).
// No profile can block a writer: best-effort profiles drop, reliable ones keep only the last samples
// (KEEP_LAST) and use a zero max-blocking time, so a slow reader never stalls the 1 kHz loop. Reliable writers keep
// a deeper history than their readers: the repair window of a reader that missed a sample (docs/runtime.md).
#include <string>

namespace alma::runtime {

enum class QosProfile {
  kSensor,   ///< best effort, volatile, keep last 5: Imu, JointState (1 kHz)
  kCommand,  ///< best effort, volatile, keep last 1: JointCommand (newest wins, never stale)
  kState,    ///< reliable (non-blocking), volatile, writer keeps 256, reader 1: RobotState, ObjectState
  kPlan,     ///< reliable (non-blocking), transient local, writer keeps 16, reader 1, asynchronous publishing:
             ///< MpcPlan, TaskReference, GaitCommand (a late joiner gets up to the last 16, the newest last)
  kStatus,   ///< reliable (non-blocking), transient local, keep last 32: ComponentStatus, SimClock
  kDefault,  ///< reliable (non-blocking), volatile, keep last 10 (ROS 2 default)
  /// reliable (non-blocking), volatile, keep last 1, asynchronous publishing: JointCommand in a lockstep simulation.
  /// A sim-clocked host waits for the acknowledgment of asynchronous samples before it answers a tick, so the joint
  /// driver has the command before the simulator's next step (docs/runtime.md, "Simulation clock").
  kLockstepCommand,
};

/// "sensor", "command", "state", "plan", "status", "default", "lockstep_command".
const char* QosProfileName(QosProfile profile);
/// Inverse of QosProfileName; throws std::invalid_argument naming the valid choices.
QosProfile QosProfileFromName(const std::string& name);

}  // namespace alma::runtime
