#pragma once
// Joint driver component (thesis (2.19)): JointCommand -> motor torques through a backend; publishes JointState
// and Imu. Inputs: /alma/joint_command (JointCommand, command QoS). Outputs: /alma/joint_state (JointState,
// sensor QoS) and /alma/imu (Imu, sensor QoS), one sample per backend measurement (1 kHz in the sim).
// Parameters: docs/sim.md ("joint driver") and docs/can-protocol.md (`can.*`). Event driven with `backend: sim`
// (runs on every simulator step); with `backend: can` at rate_hz (can.cycle: driver) or on every complete set of
// actuator STATUS frames (can.cycle: status, the hardware-in-the-loop emulator). CAN faults (silent actuator,
// actuator fault, bus-off, rejected commands) are reported on ComponentStatus while the joints are in damping.
// Command watchdog (both backends): no new JointCommand for command_timeout_cycles driver cycles (distinct
// measurements: simulator steps with backend: sim) or command_timeout_s of measurement time -> damping (kp 0,
// tau_ff 0, -kd_damping qd), JointState.fault bit kFaultCommandTimeout on every joint, ComponentStatus error_code
// kCommandTimeoutFaultCode; a new command is followed again at once (docs/deploy.md, "Fault handling").
#include "alma/joint_driver/backend.hpp"
#include "alma/joint_driver/joint_law.hpp"
#include "alma/runtime/component.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/subscription.hpp"

#include <atomic>
#include <memory>

namespace alma::joint_driver {

class CanBackend;

/// JointState.fault bit of every joint while the command watchdog holds the joints in damping.
inline constexpr std::uint16_t kFaultCommandTimeout = 1u << 3;
/// ComponentStatus.error_code while the command watchdog holds the joints in damping.
inline constexpr int kCommandTimeoutFaultCode = 810;

class JointDriverComponent : public runtime::Component {
 public:
  explicit JointDriverComponent(const runtime::ComponentContext& context) : Component(context) {}
  /// Measurements processed while Active (tests).
  std::uint64_t Processed() const { return processed_.load(); }
  /// The CAN backend (null with backend: sim); tests read its statistics.
  const CanBackend* Can() const { return can_; }
  /// JointCommand samples received (tests).
  std::uint64_t CommandsReceived() const { return command_sub_ ? command_sub_->Count() : 0; }
  /// True while the command watchdog holds the joints in damping; times it fired since configure (tests).
  bool CommandTimedOut() const { return timed_out_.load(); }
  std::uint64_t CommandTimeouts() const { return command_timeouts_.load(); }

 protected:
  void DeclareParams(runtime::ParamSchema& s) override;
  void OnConfigure(const runtime::Params& p) override;
  void OnActivate() override;
  void OnDeactivate() override;
  void OnCleanup() override;
  runtime::StepStatus Step(const runtime::StepContext& step) override;

 private:
  static void OnMeasurement(void* self, const Measurement& m);
  void Process(const Measurement& m);
  std::unique_ptr<JointLaw> law_;
  std::unique_ptr<Backend> backend_;
  CanBackend* can_ = nullptr;  // backend_ when `backend: can` (impedance commands instead of torques)
  int reported_fault_ = 0;
  std::unique_ptr<runtime::Subscription<msg::JointCommand>> command_sub_;
  std::unique_ptr<runtime::Publisher<msg::JointState>> state_pub_;
  std::unique_ptr<runtime::Publisher<msg::Imu>> imu_pub_;
  JointTarget target_{static_cast<int>(msg::NUM_JOINTS)};
  JointMode idle_mode_ = JointMode::kDamping;
  msg::JointCommand command_{};
  msg::JointState state_{};
  msg::Imu imu_{};
  Measurement polled_{static_cast<int>(msg::NUM_JOINTS)};
  Eigen::VectorXd tau_ = Eigen::VectorXd::Zero(msg::NUM_JOINTS);
  std::uint16_t faults_[msg::NUM_JOINTS] = {};
  std::uint64_t timeout_ns_ = 0;
  std::uint64_t timeout_cycles_ = 3;
  std::uint64_t last_command_count_ = 0, last_command_stamp_ = 0;
  std::uint64_t cycles_since_command_ = 0;  // distinct measurements since the newest command arrived
  std::uint64_t last_cycle_seq_ = ~0ull, last_cycle_stamp_ = ~0ull;
  std::atomic<bool> timed_out_{false};
  std::atomic<std::uint64_t> command_timeouts_{0};
  std::uint64_t published_ = 0;
  std::uint64_t last_seq_ = ~0ull;
  std::atomic<bool> active_{false};
  std::atomic<std::uint64_t> processed_{0};
};

}  // namespace alma::joint_driver
