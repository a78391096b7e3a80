#pragma once
// `backend: sim`: the joint driver talks to the Bullet simulator (sim component, sim/world) over three DDS topics,
// like the CAN backend talks to the actuators over the bus (protocol and lockstep: docs/sim.md):
//   sim -> driver  /alma/sim/joint_encoders  JointState   q, qd, measured tau of step k (header.seq = k)
//   sim -> driver  /alma/sim/imu             Imu          IMU sample of step k (published before the encoders)
//   driver -> sim  /alma/sim/motor_torque    JointCommand tau_ff = motor torque for step k (header.seq = k),
//                                                         which is also the driver's lockstep answer for step k
#include "alma/joint_driver/backend.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/participant.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/subscription.hpp"

#include <memory>
#include <mutex>

namespace alma::joint_driver {

struct SimTopics {
  std::string encoders = "/alma/sim/joint_encoders";
  std::string imu = "/alma/sim/imu";
  std::string torque = "/alma/sim/motor_torque";
};

class SimBackend final : public Backend {
 public:
  SimBackend(runtime::Participant& participant, const SimTopics& topics);
  bool EventDriven() const override { return true; }
  void SetListener(Listener listener, void* context) override;
  bool Read(Measurement& out) override;
  bool Write(const Eigen::Ref<const Eigen::VectorXd>& tau, std::uint64_t seq) override;

 private:
  void OnEncoders(const msg::JointState& m);
  void OnImu(const msg::Imu& m);
  std::mutex mutex_;
  Listener listener_ = nullptr;
  void* listener_context_ = nullptr;
  Measurement latest_{static_cast<int>(msg::NUM_JOINTS)};
  Measurement scratch_{static_cast<int>(msg::NUM_JOINTS)};
  bool have_ = false;
  msg::Imu imu_{};
  bool have_imu_ = false;
  msg::JointCommand out_{};
  std::unique_ptr<runtime::Publisher<msg::JointCommand>> torque_pub_;
  std::unique_ptr<runtime::Subscription<msg::Imu>> imu_sub_;
  std::unique_ptr<runtime::Subscription<msg::JointState>> enc_sub_;  // last: its callback uses the members above
};

}  // namespace alma::joint_driver
