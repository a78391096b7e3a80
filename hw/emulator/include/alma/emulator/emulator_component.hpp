#pragma once
// Component `can_emulator`: the actuator emulator (emulator.hpp) on the buses of a CAN config.
//   mode standalone: simple rotor dynamics, answers every COMMAND/CONTROL (no DDS traffic).
//   mode hil:        hardware in the loop with the Bullet sim (docs/sim.md lockstep): on /alma/sim/joint_encoders
//                    (JointState, step k = header.seq) it sends every actuator's STATUS; when every enabled
//                    actuator has its COMMAND it publishes the torques on /alma/sim/motor_torque (JointCommand
//                    tau_ff, header.seq = k), which is the lockstep answer of step k. The IMU is not on CAN: the
//                    CAN joint driver reads /alma/sim/imu itself (can.imu_topic).
// The emulated actuators answer on the buses from configure on (powered); activate connects the simulator.
// Parameters: config (CAN config YAML, required), mode, user_prefix, command_timeout_s, sim.encoders_topic,
// sim.torque_topic.
#include <memory>

#include "alma/emulator/emulator.hpp"
#include "alma/runtime/component.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/subscription.hpp"

namespace alma::emulator {

class EmulatorComponent : public runtime::Component {
 public:
  explicit EmulatorComponent(const runtime::ComponentContext& context) : Component(context) {}
  /// The emulator (valid after configure; tests inject faults through it).
  Emulator* Get() { return emulator_.get(); }
  std::uint64_t StepsAnswered() const { return answered_.load(); }

 protected:
  void DeclareParams(runtime::ParamSchema& s) override;
  void OnConfigure(const runtime::Params& p) override;
  void OnActivate() override;
  void OnDeactivate() override;
  void OnCleanup() override;

 private:
  void OnEncoders(const msg::JointState& m);
  std::unique_ptr<Emulator> emulator_;
  std::vector<int> joint_of_actuator_;  // actuator index -> JointState index
  std::vector<double> q_, qd_, tau_;
  msg::JointCommand out_{};
  std::atomic<bool> active_{false};
  std::atomic<std::uint64_t> answered_{0};
  std::unique_ptr<runtime::Publisher<msg::JointCommand>> torque_pub_;
  std::unique_ptr<runtime::Subscription<msg::JointState>> enc_sub_;
};

}  // namespace alma::emulator
