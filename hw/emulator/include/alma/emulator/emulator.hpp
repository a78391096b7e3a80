#pragma once
// Actuator emulator (docs/can-protocol.md): answers on the CAN buses as the ALMA C actuators would.
//   standalone: every actuator is a rotor (inertia, viscous friction) integrated at cycle_hz under its own
//               impedance law; each COMMAND and CONTROL frame is answered by a STATUS at once.
//   external:   (hardware in the loop) the joint states come from outside (SetStates, one call per simulator
//               step k: a STATUS per actuator is sent then), COMMANDs are collected, and once every enabled
//               actuator has its command for step k (or after a timeout) the torques are handed to a callback
//               (the Bullet simulator's motor torques). CONTROL frames are answered at once.
// Actuator state machine: DISABLED --enable--> ENABLED --disable--> DISABLED; a latching fault -> FAULT (damping)
// --clear faults (cause gone)--> DISABLED. ENABLED without a COMMAND for watchdog_ms -> damping (fault bit 4).
// Fault injection for tests: silent actuators, dropped / malformed STATUS frames, CRC-corrupted frames, fault bits.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "alma/can/bus.hpp"
#include "alma/can/config.hpp"
#include "alma/can/protocol.hpp"

namespace alma::emulator {

/// One actuator: state machine, impedance law and (standalone) rotor dynamics. Pure (no I/O).
struct Actuator {
  can::ActuatorConfig config;
  can::ActuatorState state = can::ActuatorState::kDisabled;
  can::ImpedanceCommand command;  ///< latest COMMAND (zero gains and torque after enable)
  std::uint64_t command_ns = 0;   ///< time of the latest COMMAND (watchdog)
  double q = 0, qd = 0, tau = 0;  ///< joint state and the applied torque
  double zero_offset = 0;         ///< set zero: reported q = raw q - offset
  std::uint8_t faults = 0;        ///< ActuatorFault bits currently raised
  std::uint8_t injected = 0;      ///< latching faults forced by a test
  /// Hardware in the loop: the law is evaluated once per simulator step and held, so its PD is taken implicitly
  /// over that period for the joint's effective inertia (alma/joint_driver/joint_law.hpp, "Stable PD"), as a
  /// real actuator's kHz loop would hold it. 0: the explicit law (standalone: the rotor model integrates it).
  double stable_pd_period_s = 0.0, stable_pd_inertia = 1.0;

  void OnControl(can::ControlOp op);
  void OnCommand(const can::ImpedanceCommand& c, std::uint64_t now_ns);
  /// Torque of the law at the current state (clamped to +-tau_max); applies the watchdog and FAULT damping.
  double Torque(std::uint64_t now_ns);
  can::Status MakeStatus() const;
};

struct EmulatorOptions {
  std::string user_prefix;
  bool external = false;                 ///< hardware-in-the-loop: states from SetStates
  double command_timeout_s = 0.05;       ///< external: answer without the missing commands after this (wall)
};

class Emulator {
 public:
  /// Opens one endpoint per bus of `config`. Throws naming the bus on failure.
  Emulator(const can::CanConfig& config, const EmulatorOptions& options);
  ~Emulator();
  void Start();
  void Stop();

  int NumActuators() const { return static_cast<int>(actuators_.size()); }
  /// Index of the actuator of `joint`, -1 if none.
  int IndexOf(const std::string& joint) const;
  const std::string& JointOf(int i) const { return actuators_[static_cast<size_t>(i)].actuator.config.joint; }

  // External mode. SetStates takes q, qd, measured tau (per actuator index) of step `step` at time now_ns,
  // sends the STATUS frames and opens the command set of that step.
  using TorqueCallback = std::function<void(std::uint64_t step, const double* tau, int n)>;
  void SetTorqueCallback(TorqueCallback cb);  ///< before Start()
  void SetStates(std::uint64_t step, std::uint64_t now_ns, const double* q, const double* qd, const double* tau_meas);
  /// Hardware in the loop: the stable PD of actuator i (see Actuator). Before Start().
  void SetStablePd(int i, double period_s, double inertia);
  /// True once any actuator was enabled (the simulator should not step before the driver took over).
  bool EverEnabled() const { return ever_enabled_.load(); }

  // Fault injection.
  void SetSilent(int actuator, bool silent);             ///< stops answering (and acting) entirely
  void SetDropStatusEvery(int n);                        ///< every n-th STATUS is not sent (0: off)
  void SetMalformedStatusEvery(int n);                   ///< every n-th STATUS has a wrong length (0: off)
  void SetCorruptEvery(int n);                           ///< every n-th frame gets a CRC error (user buses)
  void InjectFault(int actuator, std::uint8_t latching); ///< raises latching fault bits (0 clears the cause)

  /// Snapshot of one actuator (tests, status output).
  Actuator Get(int i) const;
  std::uint64_t CommandsReceived() const { return commands_.load(); }
  std::uint64_t BadFrames() const { return bad_frames_.load(); }

 private:
  struct Node {
    int bus = 0;
    Actuator actuator;
    bool silent = false;
    bool commanded = false;  ///< external: has its COMMAND of the open step
  };
  void RxLoop();
  void DynamicsLoop();
  void HandleFrame(int bus, const can_frame& f, std::uint64_t now_ns);
  void SendStatus(size_t i);  // with mutex_ held
  void MaybeAnswerLocked(bool timeout);

  can::CanConfig config_;
  EmulatorOptions options_;
  std::vector<std::unique_ptr<can::Bus>> buses_;
  std::vector<Node> actuators_;
  std::vector<std::vector<int>> by_node_;  // [bus][node] -> actuator index or -1
  std::vector<double> torque_out_;
  mutable std::mutex mutex_;
  TorqueCallback torque_cb_;
  std::uint64_t step_ = 0, step_ns_ = 0, step_opened_wall_ns_ = 0;
  bool step_open_ = false;
  std::atomic<bool> ever_enabled_{false};
  std::atomic<bool> running_{false};
  std::thread rx_thread_, dyn_thread_;
  int drop_every_ = 0, malformed_every_ = 0;
  std::uint64_t status_count_ = 0;
  std::atomic<std::uint64_t> commands_{0}, bad_frames_{0};
};

}  // namespace alma::emulator
