#include "alma/joint_driver/joint_driver_component.hpp"
#include "alma/joint_driver/joint_inertia.hpp"

#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "alma/can/config.hpp"
#include "alma/joint_driver/can_backend.hpp"
#include "alma/joint_driver/limits.hpp"
#include "alma/joint_driver/sim_backend.hpp"

namespace alma::joint_driver {

void JointDriverComponent::DeclareParams(runtime::ParamSchema& s) {
  s.String("backend").Default("sim").OneOf({"sim", "can"}).Doc("sim: Bullet simulator; can: ALMA C actuators (hw/)");
  s.String("urdf").Default("").Doc("robot URDF: torque and velocity limits of the 18 joints (else tau_max/qd_max)");
  s.DoubleList("tau_max").Size(msg::NUM_JOINTS).Min(0.0).Doc("torque limits, N m (overrides the URDF)");
  s.DoubleList("qd_max").Size(msg::NUM_JOINTS).Min(0.0).Doc("velocity limits, rad/s (overrides the URDF)");
  s.Double("kd_damping").Default(2.0).Range(0.0, 1000.0).Doc("damping-mode gain, N m s / rad");
  s.Double("velocity_limit_gain").Default(5.0).Range(0.0, 1e4).Doc("brake gain beyond qd_max, N m s / rad");
  s.Double("sim.stable_pd_period_s").Default(0.001).Range(0.0, 0.1)
      .Doc("backend sim: the law's PD taken implicitly over this period with the URDF's joint inertias (0 or no urdf: explicit)");
  s.Double("command_timeout_s").Default(0.25).Range(0.0, 60.0)
      .Doc("no new JointCommand for this long (measurement time) -> damping; 0: no command watchdog at all");
  s.Int("command_timeout_cycles").Default(3).Range(0, 1000000)
      .Doc("no new JointCommand for this many driver cycles (distinct measurements) -> damping; 0: off");
  s.String("idle_mode").Default("damping").OneOf({"disabled", "damping"}).Doc("mode before the first command");
  s.Double("rate_hz").Default(1000.0).Range(1.0, 10000.0).Doc("loop rate for polling backends");
  s.String("command_topic").Default("/alma/joint_command");
  s.String("command_qos").Default("command").OneOf({"command", "lockstep_command"})
      .Doc("QoS of JointCommand, as on its publisher (the WBC): lockstep_command in a lockstep simulation");
  s.String("state_topic").Default("/alma/joint_state");
  s.String("imu_topic").Default("/alma/imu");
  s.String("sim.encoders_topic").Default("/alma/sim/joint_encoders");
  s.String("sim.imu_topic").Default("/alma/sim/imu");
  s.String("sim.torque_topic").Default("/alma/sim/motor_torque");
  s.String("can.config").Default("").Doc("backend can: bus/actuator config (config/hw/alma_c_can.yaml), relative to this file");
  s.String("can.cycle").Default("driver").OneOf({"driver", "status"})
      .Doc("driver: COMMANDs at rate_hz, STATUS replies; status: law on every complete STATUS set (emulator with the sim)");
  s.String("can.user_prefix").Default("").Doc("namespace prefix of user-space buses (tests)");
  s.String("can.imu_topic").Default("/alma/sim/imu").Doc("Imu source (the IMU is not on CAN); empty: none");
  s.Double("can.status_timeout_s").Default(0.02).Range(1e-5, 10.0)
      .Doc("cycle status: close an incomplete STATUS set this long after its first frame");
  s.Int("can.max_missed").Default(2).Range(1, 100).Doc("cycles without STATUS before an actuator counts as silent");
  s.Double("can.connect_timeout_s").Default(5.0).Range(0.01, 120.0).Doc("configure/activate: time for actuators to answer");
  s.Int("can.deactivate_damping_cycles").Default(20).Range(0, 10000).Doc("deactivate: damping cycles before DISABLE");
}

void JointDriverComponent::OnConfigure(const runtime::Params& p) {
  const int n = static_cast<int>(msg::NUM_JOINTS);
  JointLawConfig c;
  std::string urdf = p.Get<std::string>("urdf");
  if (!urdf.empty() && std::filesystem::path(urdf).is_relative() && !std::filesystem::exists(urdf)) {
    const auto alt = std::filesystem::path(p.Source()).parent_path() / urdf;  // relative to the params file
    if (std::filesystem::exists(alt)) urdf = alt.string();
  }
  if (!urdf.empty()) {
    c = LimitsFromUrdf(urdf, AlmaJointNames(), p.Get<double>("kd_damping"));
  } else if (!p.Has("tau_max") || !p.Has("qd_max")) {
    throw std::runtime_error(p.Source() + ": joint driver needs 'urdf' or both 'tau_max' and 'qd_max'");
  } else {
    c.kd_damping = Eigen::VectorXd::Constant(n, p.Get<double>("kd_damping"));
  }
  if (p.Has("tau_max")) c.tau_max = Eigen::Map<const Eigen::VectorXd>(p.Get<std::vector<double>>("tau_max").data(), n);
  if (p.Has("qd_max")) c.qd_max = Eigen::Map<const Eigen::VectorXd>(p.Get<std::vector<double>>("qd_max").data(), n);
  c.velocity_limit_gain = p.Get<double>("velocity_limit_gain");
  // backend sim: the law runs here once per simulator step and its torque is held for the step, an explicit PD
  // that the wrist's small inertia makes unstable at the WBC's default gains (joint_law.hpp, "Stable PD"). On the
  // robot (backend can) the actuators run the PD themselves.
  const double stable_period = p.Get<double>("sim.stable_pd_period_s");
  if (p.Get<std::string>("backend") == "sim" && stable_period > 0.0 && !urdf.empty()) {  // inertias from the URDF
    c.period_s = stable_period;
    c.inertia = JointInertiasFromUrdf(urdf, AlmaJointNames());
  }
  law_ = std::make_unique<JointLaw>(c);  // validates (throws naming the field)
  idle_mode_ = p.Get<std::string>("idle_mode") == "disabled" ? JointMode::kDisabled : JointMode::kDamping;
  timeout_ns_ = static_cast<std::uint64_t>(p.Get<double>("command_timeout_s") * 1e9);
  timeout_cycles_ = static_cast<std::uint64_t>(p.Get<int>("command_timeout_cycles"));
  const std::string backend = p.Get<std::string>("backend");
  SimTopics topics;
  topics.encoders = TopicName(p.Get<std::string>("sim.encoders_topic"));
  topics.imu = TopicName(p.Get<std::string>("sim.imu_topic"));
  topics.torque = TopicName(p.Get<std::string>("sim.torque_topic"));
  command_sub_ = std::make_unique<runtime::Subscription<msg::JointCommand>>(
      participant(), TopicName(p.Get<std::string>("command_topic")),
      runtime::QosProfileFromName(p.Get<std::string>("command_qos")));
  state_pub_ = std::make_unique<runtime::Publisher<msg::JointState>>(
      participant(), TopicName(p.Get<std::string>("state_topic")), runtime::QosProfile::kSensor);
  imu_pub_ = std::make_unique<runtime::Publisher<msg::Imu>>(participant(), TopicName(p.Get<std::string>("imu_topic")),
                                                           runtime::QosProfile::kSensor);
  can_ = nullptr;
  reported_fault_ = 0;
  if (backend == "can") {
    std::string path = p.Get<std::string>("can.config");
    if (path.empty())
      throw std::runtime_error(p.Source() + ": key 'can.config' is required with backend: can (e.g. config/hw/alma_c_can.yaml)");
    if (std::filesystem::path(path).is_relative() && !std::filesystem::exists(path)) {
      const auto alt = std::filesystem::path(p.Source()).parent_path() / path;
      if (std::filesystem::exists(alt)) path = alt.string();
    }
    CanBackendOptions o;
    o.user_prefix = p.Get<std::string>("can.user_prefix");
    o.master = p.Get<std::string>("can.cycle") == "driver";
    o.status_timeout_s = p.Get<double>("can.status_timeout_s");
    o.max_missed = p.Get<int>("can.max_missed");
    o.connect_timeout_s = p.Get<double>("can.connect_timeout_s");
    o.deactivate_damping_cycles = p.Get<int>("can.deactivate_damping_cycles");
    o.cycle_hz = p.Get<double>("rate_hz");
    const std::string imu = p.Get<std::string>("can.imu_topic");
    o.imu_topic = imu.empty() ? imu : TopicName(imu);
    auto can = std::make_unique<CanBackend>(can::LoadCanConfig(path), o, AlmaJointNames(), law_->Config(), &participant());
    can->Connect();  // every actuator answers, or a clear error naming the missing ones
    can_ = can.get();
    backend_ = std::move(can);
  } else {
    backend_ = std::make_unique<SimBackend>(participant(), topics);
  }
  if (backend_->EventDriven()) {
    SetRate(0.0);
    backend_->SetListener(&JointDriverComponent::OnMeasurement, this);
  } else {
    SetRate(p.Get<double>("rate_hz"));
  }
  last_command_count_ = 0;
  last_command_stamp_ = 0;
  cycles_since_command_ = 0;
  last_cycle_seq_ = last_cycle_stamp_ = ~0ull;
  timed_out_.store(false);
  command_timeouts_.store(0);
  published_ = 0;
  last_seq_ = ~0ull;
}

void JointDriverComponent::OnActivate() {
  if (can_) can_->Enable();  // every actuator ENABLED, or a clear error
  reported_fault_ = 0;
  ReportFault(0, nullptr);
  active_.store(true);
}

void JointDriverComponent::OnDeactivate() {
  active_.store(false);
  if (can_) can_->Disable();  // damping, then DISABLE
}

void JointDriverComponent::OnCleanup() {
  active_.store(false);
  ReportFault(0, nullptr);  // the text may belong to the backend
  can_ = nullptr;
  if (backend_) backend_->SetListener(nullptr, nullptr);
  backend_.reset();
  command_sub_.reset();
  state_pub_.reset();
  imu_pub_.reset();
  law_.reset();
}

void JointDriverComponent::OnMeasurement(void* self, const Measurement& m) {
  static_cast<JointDriverComponent*>(self)->Process(m);
}

runtime::StepStatus JointDriverComponent::Step(const runtime::StepContext&) {
  if (!backend_->Read(polled_)) return runtime::StepStatus::Ok();
  if (polled_.seq == last_seq_) return runtime::StepStatus::Ok();
  Process(polled_);
  return runtime::StepStatus::Ok();
}

void JointDriverComponent::Process(const Measurement& m) {
  if (!active_.load(std::memory_order_acquire)) return;  // Inactive: no actuation, no answer
  last_seq_ = m.seq;
  // Command: newest JointCommand; none yet or timed out -> idle / damping. The watchdog counts driver cycles as
  // distinct measurements (a lockstep simulator re-sending a step does not age the command) and measurement time.
  const bool new_cycle = m.seq != last_cycle_seq_ || m.stamp_ns != last_cycle_stamp_;
  last_cycle_seq_ = m.seq;
  last_cycle_stamp_ = m.stamp_ns;
  const std::uint64_t count = command_sub_->Count();
  bool have = count > 0 && command_sub_->Latest(command_);
  if (have && count != last_command_count_) {
    last_command_count_ = count;
    last_command_stamp_ = m.stamp_ns;
    cycles_since_command_ = 0;
  } else if (new_cycle && cycles_since_command_ < ~0ull) {
    ++cycles_since_command_;
  }
  // command_timeout_s = 0 turns the whole watchdog off (tests and tools that send one command).
  const bool timed_out = have && timeout_ns_ > 0 &&
                         (m.stamp_ns > last_command_stamp_ + timeout_ns_ ||
                          (timeout_cycles_ > 0 && cycles_since_command_ >= timeout_cycles_));
  if (timed_out && !timed_out_.load(std::memory_order_relaxed)) command_timeouts_.fetch_add(1);
  timed_out_.store(timed_out, std::memory_order_relaxed);
  if (have && !timed_out) {
    for (size_t j = 0; j < msg::NUM_JOINTS; ++j) {
      target_.mode[j] = static_cast<JointMode>(command_.mode()[j]);
      target_.q_des[j] = command_.q_des()[j];
      target_.qd_des[j] = command_.qd_des()[j];
      target_.tau_ff[j] = command_.tau_ff()[j];
      target_.kp[j] = command_.kp()[j];
      target_.kd[j] = command_.kd()[j];
    }
  } else {
    target_.SetMode(timed_out ? JointMode::kDamping : idle_mode_);
  }
  law_->Compute(target_, m.q, m.qd, tau_, faults_);
  int code = 0;
  const char* text = nullptr;
  if (can_) {
    can_->PrepareTargets(target_, m.q, faults_);  // impedance commands, checked; adds the backend's fault bits
    code = can_->FaultCode();
    text = can_->FaultText();
    if (code == 0) {
      for (size_t j = 0; j < msg::NUM_JOINTS && code == 0; ++j) {
        if (faults_[j] & kFaultCommandRejected) {
          code = kCanFaultRejected;
          text = "JointCommand rejected (non-finite, negative gain or beyond the actuator or joint limits): "
                 "those joints in damping, nothing of it sent";
        }
      }
    }
  }
  if (timed_out) {
    for (size_t j = 0; j < msg::NUM_JOINTS; ++j) faults_[j] |= kFaultCommandTimeout;
    if (code == 0) {  // a CAN fault is the more severe report
      code = kCommandTimeoutFaultCode;
      text = "command watchdog: no new JointCommand within command_timeout_cycles / command_timeout_s: joints in "
             "damping until commands resume";
    }
  }
  if (code != reported_fault_) {  // one line per change (unbuffered stderr, no allocation)
    if (code == kCanFaultRejected || code == kCommandTimeoutFaultCode) {
      std::fprintf(stderr, "[%s] %s\n", Name().c_str(), text);
    } else if (reported_fault_ == kCommandTimeoutFaultCode && !timed_out) {
      std::fprintf(stderr, "[%s] command watchdog: JointCommand resumed, following it again\n", Name().c_str());
    }
    reported_fault_ = code;
    ReportFault(code, text);
  }
  // JointState and Imu, stamped with the measurement time (sim time with backend: sim).
  runtime::FillHeader(state_.header(), m.stamp_ns, published_, "base");
  for (size_t j = 0; j < msg::NUM_JOINTS; ++j) {
    state_.q()[j] = m.q[j];
    state_.qd()[j] = m.qd[j];
    state_.tau()[j] = m.tau[j];
    state_.fault()[j] = faults_[j];
  }
  runtime::FillHeader(imu_.header(), m.stamp_ns, published_, "base");
  for (int i = 0; i < 4; ++i) imu_.orientation()[i] = m.imu_orientation[i];
  for (int i = 0; i < 3; ++i) {
    imu_.angular_velocity()[i] = m.imu_angular_velocity[i];
    imu_.linear_acceleration()[i] = m.imu_linear_acceleration[i];
  }
  imu_.orientation_valid(m.imu_valid);
  imu_pub_->Publish(imu_);
  state_pub_->Publish(state_);
  if (can_) {
    can_->SendPrepared();  // the COMMANDs; with the emulator in the loop they complete the simulator's step
  } else {
    backend_->Write(tau_, m.seq);  // last: in lockstep this answer lets the simulator take its next step
  }
  ++published_;
  processed_.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace alma::joint_driver
