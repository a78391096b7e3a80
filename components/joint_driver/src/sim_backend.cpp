#include "alma/joint_driver/sim_backend.hpp"

#include <algorithm>

namespace alma::joint_driver {

SimBackend::SimBackend(runtime::Participant& participant, const SimTopics& topics) {
  torque_pub_ = std::make_unique<runtime::Publisher<msg::JointCommand>>(participant, topics.torque,
                                                                         runtime::QosProfile::kState);
  imu_sub_ = std::make_unique<runtime::Subscription<msg::Imu>>(participant, topics.imu, runtime::QosProfile::kState,
                                                              [this](const msg::Imu& m) { OnImu(m); });
  enc_sub_ = std::make_unique<runtime::Subscription<msg::JointState>>(
      participant, topics.encoders, runtime::QosProfile::kState, [this](const msg::JointState& m) { OnEncoders(m); });
}

void SimBackend::SetListener(Listener listener, void* context) {
  std::lock_guard<std::mutex> lock(mutex_);
  listener_ = listener;
  listener_context_ = context;
}

void SimBackend::OnImu(const msg::Imu& m) {
  std::lock_guard<std::mutex> lock(mutex_);
  imu_ = m;
  have_imu_ = true;
}

void SimBackend::OnEncoders(const msg::JointState& m) {
  Listener listener = nullptr;
  void* context = nullptr;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    Measurement& s = scratch_;
    s.stamp_ns = m.header().stamp_ns();
    s.seq = m.header().seq();
    for (size_t j = 0; j < msg::NUM_JOINTS; ++j) {
      s.q[j] = m.q()[j];
      s.qd[j] = m.qd()[j];
      s.tau[j] = m.tau()[j];
    }
    s.imu_valid = have_imu_ && imu_.orientation_valid();
    std::copy(imu_.orientation().begin(), imu_.orientation().end(), s.imu_orientation);
    std::copy(imu_.angular_velocity().begin(), imu_.angular_velocity().end(), s.imu_angular_velocity);
    std::copy(imu_.linear_acceleration().begin(), imu_.linear_acceleration().end(), s.imu_linear_acceleration);
    latest_.stamp_ns = s.stamp_ns;
    latest_.seq = s.seq;
    latest_.q = s.q;
    latest_.qd = s.qd;
    latest_.tau = s.tau;
    latest_.imu_valid = s.imu_valid;
    std::copy(s.imu_orientation, s.imu_orientation + 4, latest_.imu_orientation);
    std::copy(s.imu_angular_velocity, s.imu_angular_velocity + 3, latest_.imu_angular_velocity);
    std::copy(s.imu_linear_acceleration, s.imu_linear_acceleration + 3, latest_.imu_linear_acceleration);
    have_ = true;
    listener = listener_;
    context = listener_context_;
  }
  // The driver's law runs here, on the receive thread (event driven); scratch_ is only written by this callback.
  if (listener) listener(context, scratch_);
}

bool SimBackend::Read(Measurement& out) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!have_) return false;
  out.stamp_ns = latest_.stamp_ns;
  out.seq = latest_.seq;
  out.q = latest_.q;
  out.qd = latest_.qd;
  out.tau = latest_.tau;
  out.imu_valid = latest_.imu_valid;
  std::copy(latest_.imu_orientation, latest_.imu_orientation + 4, out.imu_orientation);
  std::copy(latest_.imu_angular_velocity, latest_.imu_angular_velocity + 3, out.imu_angular_velocity);
  std::copy(latest_.imu_linear_acceleration, latest_.imu_linear_acceleration + 3, out.imu_linear_acceleration);
  return true;
}

bool SimBackend::Write(const Eigen::Ref<const Eigen::VectorXd>& tau, std::uint64_t seq) {
  runtime::FillHeader(out_.header(), 0, seq, "motor_torque");
  for (size_t j = 0; j < msg::NUM_JOINTS; ++j) {
    out_.mode()[j] = msg::JOINT_MODE_ACTIVE;
    out_.tau_ff()[j] = j < static_cast<size_t>(tau.size()) ? tau[j] : 0.0;
    out_.q_des()[j] = out_.qd_des()[j] = out_.kp()[j] = out_.kd()[j] = 0.0;
  }
  return torque_pub_->Publish(out_);
}

}  // namespace alma::joint_driver
