#include "alma/emulator/emulator_component.hpp"

#include <filesystem>
#include <stdexcept>

#include "alma/joint_driver/joint_inertia.hpp"
#include "alma/joint_driver/limits.hpp"

namespace alma::emulator {

void EmulatorComponent::DeclareParams(runtime::ParamSchema& s) {
  s.String("config").Required().Doc("CAN bus/actuator config (config/hw/alma_c_can.yaml), relative to this file");
  s.String("mode").Default("standalone").OneOf({"standalone", "hil"}).Doc("standalone dynamics or Bullet in the loop");
  s.String("user_prefix").Default("").Doc("namespace prefix of the user-space buses (tests)");
  s.Double("command_timeout_s").Default(0.05).Range(1e-4, 10.0)
      .Doc("hil: answer the simulator without the missing COMMANDs after this wall time");
  s.String("sim.encoders_topic").Default("/alma/sim/joint_encoders");
  s.String("sim.torque_topic").Default("/alma/sim/motor_torque");
  s.String("urdf").Default("").Doc("hil: robot URDF whose joint inertias give the actuators' stable PD");
  s.Double("stable_pd_period_s").Default(0.001).Range(0.0, 0.1)
      .Doc("hil: the law is held for this period (the simulator step); its PD is taken implicitly (0: explicit)");
}

void EmulatorComponent::OnConfigure(const runtime::Params& p) {
  std::string path = p.Get<std::string>("config");
  if (std::filesystem::path(path).is_relative() && !std::filesystem::exists(path)) {
    const auto alt = std::filesystem::path(p.Source()).parent_path() / path;
    if (std::filesystem::exists(alt)) path = alt.string();
  }
  const can::CanConfig config = can::LoadCanConfig(path);
  EmulatorOptions o;
  o.user_prefix = p.Get<std::string>("user_prefix");
  o.external = p.Get<std::string>("mode") == "hil";
  o.command_timeout_s = p.Get<double>("command_timeout_s");
  emulator_ = std::make_unique<Emulator>(config, o);
  SetRate(0.0);
  // The actuators are powered from configure on (they answer QUERY/ENABLE, so a joint driver configured in
  // parallel finds them); activate only connects the simulator (hil).
  if (!o.external) {
    emulator_->Start();
    return;
  }
  const auto& names = joint_driver::AlmaJointNames();
  joint_of_actuator_.assign(static_cast<size_t>(emulator_->NumActuators()), -1);
  for (int i = 0; i < emulator_->NumActuators(); ++i) {
    const auto it = std::find(names.begin(), names.end(), emulator_->JointOf(i));
    if (it == names.end())
      throw std::runtime_error(path + ": joint '" + emulator_->JointOf(i) + "' is not an ALMA C joint (hil mode)");
    joint_of_actuator_[static_cast<size_t>(i)] = static_cast<int>(it - names.begin());
  }
  // The law runs once per simulator step and is held: stable PD with the joints' inertias (joint_law.hpp).
  const std::string urdf = p.Get<std::string>("urdf");
  const double period = p.Get<double>("stable_pd_period_s");
  if (!urdf.empty() && period > 0.0) {
    const Eigen::VectorXd inertia = joint_driver::JointInertiasFromUrdf(urdf, names);
    for (int i = 0; i < emulator_->NumActuators(); ++i)
      emulator_->SetStablePd(i, period, inertia[joint_of_actuator_[static_cast<size_t>(i)]]);
  }
  q_.assign(joint_of_actuator_.size(), 0.0);
  qd_ = tau_ = q_;
  torque_pub_ = std::make_unique<runtime::Publisher<msg::JointCommand>>(
      participant(), TopicName(p.Get<std::string>("sim.torque_topic")), runtime::QosProfile::kState);
  emulator_->SetTorqueCallback([this](std::uint64_t step, const double* tau, int n) {
    runtime::FillHeader(out_.header(), 0, step, "motor_torque");
    for (size_t j = 0; j < msg::NUM_JOINTS; ++j) {
      out_.mode()[j] = msg::JOINT_MODE_ACTIVE;
      out_.tau_ff()[j] = 0.0;
      out_.q_des()[j] = out_.qd_des()[j] = out_.kp()[j] = out_.kd()[j] = 0.0;
    }
    for (int i = 0; i < n; ++i) out_.tau_ff()[static_cast<size_t>(joint_of_actuator_[static_cast<size_t>(i)])] = tau[i];
    torque_pub_->Publish(out_);
    answered_.fetch_add(1);
  });
  enc_sub_ = std::make_unique<runtime::Subscription<msg::JointState>>(
      participant(), TopicName(p.Get<std::string>("sim.encoders_topic")), runtime::QosProfile::kState,
      [this](const msg::JointState& m) { OnEncoders(m); });
  emulator_->Start();
}

void EmulatorComponent::OnEncoders(const msg::JointState& m) {
  if (!active_.load()) return;
  for (size_t i = 0; i < joint_of_actuator_.size(); ++i) {
    const auto j = static_cast<size_t>(joint_of_actuator_[i]);
    q_[i] = m.q()[j];
    qd_[i] = m.qd()[j];
    tau_[i] = m.tau()[j];
  }
  emulator_->SetStates(m.header().seq(), m.header().stamp_ns(), q_.data(), qd_.data(), tau_.data());
}

void EmulatorComponent::OnActivate() { active_.store(true); }

void EmulatorComponent::OnDeactivate() { active_.store(false); }

void EmulatorComponent::OnCleanup() {
  active_.store(false);
  enc_sub_.reset();
  if (emulator_) emulator_->Stop();
  emulator_.reset();
  torque_pub_.reset();
}

}  // namespace alma::emulator
