#pragma once
// `backend: can`: the joint driver speaks the ALMA C actuator protocol (docs/can-protocol.md) on the CAN buses of a
// config (config/hw/alma_c_can.yaml), over SocketCAN on the robot or the user-space bus against the emulator.
//   configure  Connect(): every actuator must answer a QUERY (error naming the missing joints, buses and node ids)
//   activate   Enable(): CLEAR_FAULTS + ENABLE, every actuator must report ENABLED
//   cycle      one COMMAND per actuator (impedance q*, qd*, kp, kd, tau_ff: the actuator runs law (2.19) itself),
//              answered by one STATUS. master: the driver paces the cycle (Read() at rate_hz closes the set of
//              replies); otherwise (hardware in the loop) event driven: the law runs on every complete STATUS set.
//   deactivate Disable(): damping (kp = 0, kd > 0) for a few cycles, then DISABLE.
// Safety: a command that is non-finite, has negative gains, a tau_ff beyond the joint's torque limit or a value
// outside the actuator's ranges is never sent: that joint gets damping and kFaultCommandRejected. An actuator that misses max_missed
// cycles in a row, reports a latching fault or the FAULT state, or a bus that goes bus-off, latches a fault: every
// joint goes to damping and FaultText() names the cause (reported on ComponentStatus) until the next Enable().
// The IMU is not on CAN: the backend reads an Imu topic (/alma/sim/imu with the simulator).
#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "alma/can/bus.hpp"
#include "alma/can/config.hpp"
#include "alma/joint_driver/backend.hpp"
#include "alma/joint_driver/joint_law.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/participant.hpp"
#include "alma/runtime/subscription.hpp"

namespace alma::joint_driver {

/// JointState.fault bits set by the CAN backend (bits 0-2 are the law's).
enum CanJointFault : std::uint16_t {
  kFaultCommandRejected = 1u << 8,  ///< the command was not sent (NaN, negative gain, out of range): damping
  kFaultStatusMissing = 1u << 9,    ///< no STATUS this cycle: the previous values are held
  kFaultActuatorSilent = 1u << 10,  ///< no STATUS for max_missed cycles (latched)
  kFaultActuatorFault = 1u << 11,   ///< the actuator reports FAULT or a latching fault bit (latched)
  kFaultBusOff = 1u << 12,          ///< its bus went bus-off (latched)
  kFaultSafetyDamping = 1u << 13,   ///< damping because of a latched fault somewhere
};

/// ComponentStatus error codes of the CAN backend's faults.
enum CanFaultCode : int { kCanFaultNone = 0, kCanFaultSilent = 801, kCanFaultActuator = 802, kCanFaultBusOff = 803,
                          kCanFaultRejected = 804 };

struct CanBackendOptions {
  std::string user_prefix;           ///< user-space bus namespace (tests)
  bool master = true;                ///< the driver paces the cycle (else event driven on STATUS sets)
  double status_timeout_s = 0.02;    ///< event driven: an incomplete set is closed this long after its first STATUS
  int max_missed = 2;                ///< consecutive cycles without STATUS -> silent
  double connect_timeout_s = 5.0;    ///< Connect()/Enable(): how long actuators may take to answer
  int deactivate_damping_cycles = 20;
  double cycle_hz = 1000.0;
  std::string imu_topic;             ///< Imu source ("" = none)
};

struct CanBackendStats {
  std::uint64_t cycles = 0, missing = 0, bad_frames = 0, rejected = 0, error_frames = 0;
};

class CanBackend final : public Backend {
 public:
  /// Opens every bus of `config` and maps its actuators onto `joint_names` (every joint needs one actuator).
  /// kd_damping, tau_max, qd_max: per joint (the law's). Throws naming the file, joint or bus.
  CanBackend(const can::CanConfig& config, const CanBackendOptions& options, const std::vector<std::string>& joint_names,
             const JointLawConfig& limits, runtime::Participant* participant);
  ~CanBackend() override;

  void Connect();
  void Enable();
  void Disable();

  bool EventDriven() const override { return !options_.master; }
  void SetListener(Listener listener, void* context) override;
  /// master: closes the cycle (replies since the last commands) and returns the measurement; event driven: the
  /// latest closed set. Real-time safe.
  bool Read(Measurement& out) override;
  /// Torque-only commands (kp = kd = 0, tau_ff = tau); same checks as WriteTargets.
  bool Write(const Eigen::Ref<const Eigen::VectorXd>& tau, std::uint64_t seq) override;
  /// The CAN path: one impedance COMMAND per joint from the driver's target (modes, checks, damping), `faults`
  /// (n, from the law) gains the backend's bits. Prepare computes and checks, Send puts them on the buses (so that
  /// JointState can be published in between); WriteTargets does both. Real-time safe.
  void PrepareTargets(const JointTarget& target, const Eigen::Ref<const Eigen::VectorXd>& q_meas, std::uint16_t* faults);
  void SendPrepared();
  void WriteTargets(const JointTarget& target, const Eigen::Ref<const Eigen::VectorXd>& q_meas, std::uint16_t* faults) {
    PrepareTargets(target, q_meas, faults);
    SendPrepared();
  }

  /// Latched fault (kCanFault*, 0: none) and its text (valid until the next Enable() or destruction).
  int FaultCode() const { return fault_code_.load(std::memory_order_acquire); }
  const char* FaultText() const { return fault_text_.load(std::memory_order_acquire); }
  CanBackendStats Stats() const;
  /// Durations (us) of the closed cycles: set closed -> every COMMAND sent (bench). Copies the last `max` values.
  std::vector<double> CycleTimesUs(size_t max = 1u << 16) const;

 private:
  struct Act {
    int bus = 0, node = 0, joint = 0;
    can::Scaling scaling;
    can::Status status;
    bool have = false, fresh = false;
    int missed = 0;
    std::string who, silent_text, fault_text;
  };
  void RxLoop();
  void OnFrame(int bus, const can_frame& f);
  void CloseCycleLocked();          // builds measurement_ from the set; latches faults
  void SendCommand(Act& a, const can::ImpedanceCommand& c);
  void SendDampingAll();
  void SendControlAll(can::ControlOp op);
  void Latch(int code, const char* text);
  void WaitAll(const char* what, can::ControlOp op, const std::function<bool(const Act&)>& ok, bool throw_on_timeout,
               double timeout_s);
  std::uint64_t NowNs() const;

  can::CanConfig config_;
  CanBackendOptions options_;
  JointLawConfig limits_;
  std::vector<std::unique_ptr<can::Bus>> buses_;
  std::vector<std::string> bus_off_text_;
  std::vector<Act> acts_;                  // one per joint, in joint order
  std::vector<std::vector<int>> by_node_;  // [bus][node] -> act index
  std::vector<std::uint8_t> bus_off_;
  std::vector<std::uint16_t> joint_faults_;  // backend bits per joint of the closed cycle
  std::vector<std::uint64_t> replies_;       // STATUS frames per act (handshakes)
  JointTarget torque_target_;
  std::vector<can::ImpedanceCommand> prepared_;
  std::vector<std::uint16_t> torque_faults_;
  mutable std::mutex mutex_;
  Measurement measurement_;
  Measurement scratch_;
  bool have_measurement_ = false;
  std::uint64_t cycle_ = 0;
  int fresh_count_ = 0;
  std::uint64_t set_first_ns_ = 0;
  std::uint64_t cycle_start_ns_ = 0;
  std::atomic<bool> cycling_{false}, enabled_{false}, damping_out_{false}, wrote_{false};
  std::atomic<bool> running_{true};
  std::atomic<int> fault_code_{0};
  std::atomic<const char*> fault_text_{nullptr};
  std::atomic<bool> latched_{false};
  Listener listener_ = nullptr;
  void* listener_context_ = nullptr;
  std::thread rx_thread_;
  std::atomic<std::uint64_t> missing_{0}, bad_frames_{0}, rejected_{0}, error_frames_{0}, closed_{0};
  std::vector<double> cycle_us_;
  std::atomic<std::uint64_t> cycle_us_count_{0};
  // IMU (not on CAN).
  std::mutex imu_mutex_;
  msg::Imu imu_{};
  bool have_imu_ = false;
  std::uint64_t last_imu_seq_ = ~0ull, last_stamp_ = 0;
  std::unique_ptr<runtime::Subscription<msg::Imu>> imu_sub_;
};

}  // namespace alma::joint_driver
