#include "alma/wbc/wbc_component.hpp"

#include "alma/paths/data_dir.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace alma::wbc {

namespace {

constexpr int kNumJoints = static_cast<int>(msg::NUM_JOINTS);

std::string ResolvePath(const std::string& path, const std::string& source) {
  if (path.empty() || !std::filesystem::path(path).is_relative() || std::filesystem::exists(path)) return path;
  const auto alt = std::filesystem::path(source).parent_path() / path;  // relative to the params file
  return std::filesystem::exists(alt) ? alt.string() : path;
}

template <size_t N>
bool Finite(const std::array<double, N>& a) {
  for (double x : a)
    if (!std::isfinite(x)) return false;
  return true;
}

}  // namespace

const char* ToString(WbcFault fault) {
  switch (fault) {
    case WbcFault::kNone: return "none";
    case WbcFault::kNoState: return "no robot state";
    case WbcFault::kInvalidState: return "invalid robot state";
    case WbcFault::kStaleState: return "stale robot state";
    case WbcFault::kNoPlan: return "no plan";
    case WbcFault::kInvalidPlan: return "invalid plan";
    case WbcFault::kStalePlan: return "stale plan";
    case WbcFault::kWbcRejected: return "wbc rejected input";
    case WbcFault::kWbcHolding: return "wbc holding last command";
    case WbcFault::kWbcFault: return "wbc fault (latched)";
    case WbcFault::kPlanLost: return "planner lost: standing";
  }
  return "unknown";
}

PlanView ViewOf(const msg::MpcPlan& p) {
  PlanView v;
  v.t0_ns = p.t0_ns();
  v.dt = p.dt();
  v.nodes = static_cast<int>(p.nodes());
  v.nx = static_cast<int>(p.nx());
  v.nu = static_cast<int>(p.nu());
  v.x = p.x().data();
  v.x_size = p.x().size();
  v.u = p.u().data();
  v.u_size = p.u().size();
  v.foot_contact = p.foot_contact().data();
  v.foot_contact_size = p.foot_contact().size();
  v.manip_contact = p.manip_contact().data();
  v.manip_contact_size = p.manip_contact().size();
  v.has_gains = p.has_gains();
  v.gain_nodes = static_cast<int>(p.gain_nodes());
  v.gains = p.gains().data();
  v.gains_size = p.gains().size();
  v.solver_status = p.solver_status();
  return v;
}

void WbcComponent::DeclareParams(runtime::ParamSchema& s) {
  s.String("urdf").Default(alma::paths::DefaultRobotUrdf()).Doc("robot URDF (relative: to the params file)");
  s.StringList("contact_frames").Default(std::vector<std::string>{})
      .Doc("WBC contact frames (empty: feet, ARM_EE, ARM_ELBOW of the model)");
  s.StringList("foot_frames").Default(std::vector<std::string>{"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"})
      .Doc("planner feet in the bit order of MpcPlan.foot_contact");
  s.StringList("manipulation_frames").Default(std::vector<std::string>{"ARM_EE"})
      .Doc("the planner's manipulation contact points n_mp (pair k = j n_mp + i acts on frame i)");
  s.IntList("object_dofs").Default(std::vector<int64_t>{}).Range(1, 16)
      .Doc("degrees of freedom of each planner object (fixes nx, nu of the expected MpcPlan)");
  s.Int("previous_arm_velocities").Default(0).Range(0, 18)
      .Doc("arm joint velocities of the previous node at the end of the plan's state (the planner's arm joint "
           "count when its weights.arm_joint_acceleration > 0; fixes nx with object_dofs)");
  s.Double("rate_hz").Default(400.0).Range(1.0, 5000.0);
  s.Double("plan_timeout_s").Default(0.5).Range(1e-3, 60.0).Doc("plan older than this (t - t0) -> damping");
  s.Double("plan_max_lead_s").Default(0.05).Range(0.0, 10.0).Doc("plan t0 may be ahead of the clock by this");
  s.Double("state_timeout_s").Default(0.1).Range(1e-3, 60.0).Doc("no new RobotState for this long -> damping");
  s.Bool("use_feedback").Default(true).Doc("u = u_k + K_k (x - x*) when the plan carries gains");
  s.Bool("acceleration_feedforward").Default(true)
      .Doc("base acceleration feed-forward from the planned momentum rate (2.5) (docs/wbc.md)");
  s.Bool("joint_acceleration_feedforward").Default(false)
      .Doc("joint references as a first-order hold of the planned joint velocities, their rate fed forward");
  s.String("mode").Default("hierarchical").OneOf({"hierarchical", "weighted"});
  s.Double("friction_coefficient").Default(0.6).Range(0.05, 2.0);
  s.Double("base_kp_lin").Default(400.0).Range(0.0, 1e5);
  s.Double("base_kd_lin").Default(40.0).Range(0.0, 1e4);
  s.Double("base_kp_ang").Default(400.0).Range(0.0, 1e5);
  s.Double("base_kd_ang").Default(40.0).Range(0.0, 1e4);
  s.Double("swing_kp").Default(400.0).Range(0.0, 1e5);
  s.Double("swing_kd").Default(40.0).Range(0.0, 1e4);
  s.Double("arm_kp").Default(400.0).Range(0.0, 1e5);
  s.Double("arm_kd").Default(40.0).Range(0.0, 1e4);
  s.DoubleList("joint_kp").Size(msg::NUM_JOINTS).Range(0.0, 1e4).Doc("output kp of (2.19), N m / rad (default 0)");
  s.DoubleList("joint_kd").Size(msg::NUM_JOINTS).Range(0.0, 1e3).Doc("output kd of (2.19), N m s / rad (default 2)");
  s.Double("damping_kd").Default(5.0).Range(0.01, 1e3).Doc("kd of the damping command, N m s / rad");
  s.Double("startup_hold_kp").Default(200.0).Range(0.0, 1e4)
      .Doc("before the first active command: hold the first measured joint positions with this kp (0: damping)");
  s.Double("startup_hold_kd").Default(4.0).Range(0.0, 1e3).Doc("kd of the start-up hold, N m s / rad");
  s.Double("plan_hold_s").Default(0.2).Range(1e-3, 60.0)
      .Doc("after tracking: no new MpcPlan for this long -> stand (joint PD with the start-up hold gains on the "
           "joints measured then) until a new plan; keep it below plan_timeout_s");
  s.Double("state_max_age_s").Default(0.0).Range(0.0, 60.0)
      .Doc("RobotState stamped longer ago than this (cycle clock) -> damping; 0: off (needs one clock: clock: sim)");
  s.Int("max_consecutive_failures").Default(3).Range(1, 1000);
  s.IntList("release_objects").Default(std::vector<int64_t>{}).Range(0, 63)
      .Doc("planner objects (balls) held at start whose release this WBC times (docs/wbc.md, \"Release timing\")");
  s.StringList("release_frames").Default(std::vector<std::string>{})
      .Doc("the frame holding each release_objects entry");
  s.StringList("release_names").Default(std::vector<std::string>{})
      .Doc("the name of each release_objects entry on Grasp (the scenario's object id)");
  s.DoubleList("release_landing_heights").Default(std::vector<double>{}).Range(-10.0, 10.0)
      .Doc("[m] height of each ball's centre when it lands (its radius on flat ground)");
  s.Double("release_window_s").Default(0.05).Range(0.0, 1.0)
      .Doc("a held ball may be let go this much before the plan's release, at the best instant of the throw");
  s.Double("release_tolerance_m").Default(0.005).Range(0.0, 1.0)
      .Doc("rise of the measured landing error above its minimum in the window that lets go");
  s.Double("release_force_threshold").Default(1.0).Range(0.0, 1e3)
      .Doc("[N] a planned push at or below this is none (as the planner's release_force_threshold)");
  s.String("grasp_command_topic").Default("/alma/grasp_command");
  s.String("plan_topic").Default("/alma/mpc_plan");
  s.String("robot_state_topic").Default("/alma/robot_state");
  s.String("command_topic").Default("/alma/joint_command");
  s.String("command_qos").Default("command").OneOf({"command", "lockstep_command"})
      .Doc("QoS of JointCommand: lockstep_command (reliable, acknowledged before a lockstep host answers its tick) "
           "in a lockstep simulation, with the same on the joint driver");
}

void WbcComponent::OnConfigure(const runtime::Params& p) {
  const std::string urdf = ResolvePath(p.Get<std::string>("urdf"), p.Source());
  model_ = std::make_unique<model::Model>(model::Model::FromUrdfFile(urdf, model::ModelOptions::AlmaC()));
  if (model_->nj() != kNumJoints)
    throw std::runtime_error(p.Source() + ": key 'urdf': " + urdf + " has " + std::to_string(model_->nj()) +
                             " joints, JointCommand carries " + std::to_string(kNumJoints));
  WbcConfig c;
  c.contact_frames = p.Get<std::vector<std::string>>("contact_frames");
  c.friction_coefficient = p.Get<double>("friction_coefficient");
  c.base_kp_lin = p.Get<double>("base_kp_lin");
  c.base_kd_lin = p.Get<double>("base_kd_lin");
  c.base_kp_ang = p.Get<double>("base_kp_ang");
  c.base_kd_ang = p.Get<double>("base_kd_ang");
  c.swing_kp = p.Get<double>("swing_kp");
  c.swing_kd = p.Get<double>("swing_kd");
  c.arm_kp = p.Get<double>("arm_kp");
  c.arm_kd = p.Get<double>("arm_kd");
  if (p.Has("joint_kp"))
    c.joint_kp = Eigen::Map<const Eigen::VectorXd>(p.Get<std::vector<double>>("joint_kp").data(), kNumJoints);
  if (p.Has("joint_kd"))
    c.joint_kd = Eigen::Map<const Eigen::VectorXd>(p.Get<std::vector<double>>("joint_kd").data(), kNumJoints);
  damping_kd_ = p.Get<double>("damping_kd");
  hold_kp_ = p.Get<double>("startup_hold_kp");
  hold_kd_ = p.Get<double>("startup_hold_kd");
  plan_hold_ns_ = static_cast<uint64_t>(p.Get<double>("plan_hold_s") * 1e9);
  state_max_age_ns_ = static_cast<uint64_t>(p.Get<double>("state_max_age_s") * 1e9);
  if (p.Get<double>("plan_hold_s") >= p.Get<double>("plan_timeout_s"))
    std::fprintf(stderr, "[%s] warning: plan_hold_s >= plan_timeout_s: a lost planner's last plan goes stale "
                 "(damping) before the stand\n", Name().c_str());
  c.damping_kd = damping_kd_;
  c.max_consecutive_failures = p.Get<int>("max_consecutive_failures");
  c.mode = p.Get<std::string>("mode") == "weighted" ? HqpMode::Weighted : HqpMode::Hierarchical;
  try {
    wbc_ = std::make_unique<WholeBodyController>(*model_, c);
    PlanAdapterConfig a;
    a.num_joints = kNumJoints;
    a.foot_frames = p.Get<std::vector<std::string>>("foot_frames");
    a.manipulation_frames = p.Get<std::vector<std::string>>("manipulation_frames");
    for (int64_t d : p.Get<std::vector<int64_t>>("object_dofs")) a.object_dofs.push_back(static_cast<int>(d));
    a.previous_arm_velocities = p.Get<int>("previous_arm_velocities");
    a.use_feedback = p.Get<bool>("use_feedback");
    a.acceleration_feedforward = p.Get<bool>("acceleration_feedforward");
    a.joint_acceleration_feedforward = p.Get<bool>("joint_acceleration_feedforward");
    a.max_age_s = p.Get<double>("plan_timeout_s");
    a.max_lead_s = p.Get<double>("plan_max_lead_s");
    adapter_ = std::make_unique<PlanAdapter>(*model_, a, wbc_->contact_frames());
    const auto objects = p.Get<std::vector<int64_t>>("release_objects");
    const auto frames = p.Get<std::vector<std::string>>("release_frames");
    release_names_ = p.Get<std::vector<std::string>>("release_names");
    const auto heights = p.Get<std::vector<double>>("release_landing_heights");
    if (frames.size() != objects.size() || release_names_.size() != objects.size() || heights.size() != objects.size())
      throw std::invalid_argument("keys 'release_frames', 'release_names' and 'release_landing_heights' need one "
                                  "entry per 'release_objects' entry (" + std::to_string(objects.size()) + ")");
    releases_.clear();
    for (size_t i = 0; i < objects.size(); ++i) {
      if (release_names_[i].empty() || release_names_[i].size() >= grasp_.name().size())
        throw std::invalid_argument("key 'release_names': entry " + std::to_string(i) + " must have 1 to " +
                                    std::to_string(grasp_.name().size() - 1) + " characters");
      ReleaseTimingConfig r;
      r.object = static_cast<int>(objects[i]);
      r.frame = frames[i];
      r.landing_height = heights[i];
      r.window_s = p.Get<double>("release_window_s");
      r.tolerance_m = p.Get<double>("release_tolerance_m");
      r.force_threshold = p.Get<double>("release_force_threshold");
      releases_.emplace_back(*model_, a, r);
    }
    release_sent_.assign(releases_.size(), 0);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(p.Source() + ": " + e.what());
  }
  if (adapter_->expected_nx() > static_cast<int>(msg::MAX_PLAN_NX) ||
      adapter_->expected_nu() > static_cast<int>(msg::MAX_PLAN_NU))
    throw std::runtime_error(p.Source() + ": the configured planner layout is larger than MpcPlan can carry");
  ref_ = wbc_->MakeReference();
  cmd_ = wbc_->MakeCommand();
  q_ = model_->Neutral();
  v_ = Eigen::VectorXd::Zero(model_->nv());
  state_timeout_ns_ = static_cast<uint64_t>(p.Get<double>("state_timeout_s") * 1e9);
  // Capacity for the largest plan, so that copying a received plan never allocates in Step().
  plan_.x().reserve(static_cast<size_t>(msg::MAX_PLAN_NODES) * msg::MAX_PLAN_NX);
  plan_.u().reserve(static_cast<size_t>(msg::MAX_PLAN_NODES) * msg::MAX_PLAN_NU);
  plan_.foot_contact().reserve(msg::MAX_PLAN_NODES);
  plan_.manip_contact().reserve(msg::MAX_PLAN_NODES);
  plan_.gains().reserve(static_cast<size_t>(msg::MAX_GAIN_NODES) * msg::MAX_PLAN_NU * msg::MAX_PLAN_NX);
  plan_sub_ = std::make_unique<runtime::Subscription<msg::MpcPlan>>(
      participant(), TopicName(p.Get<std::string>("plan_topic")), runtime::QosProfile::kPlan);
  state_sub_ = std::make_unique<runtime::Subscription<msg::RobotState>>(
      participant(), TopicName(p.Get<std::string>("robot_state_topic")), runtime::QosProfile::kState);
  cmd_pub_ = std::make_unique<runtime::Publisher<msg::JointCommand>>(
      participant(), TopicName(p.Get<std::string>("command_topic")),
      runtime::QosProfileFromName(p.Get<std::string>("command_qos")));
  if (!releases_.empty())
    grasp_pub_ = std::make_unique<runtime::Publisher<msg::Grasp>>(
        participant(), TopicName(p.Get<std::string>("grasp_command_topic")), runtime::QosProfile::kStatus);
  SetRate(p.Get<double>("rate_hz"));
}

void WbcComponent::OnActivate() {
  wbc_->Reset();  // clears a latched WBC fault
  last_state_count_ = 0;
  last_state_ns_ = 0;
  last_plan_count_ = 0;
  plan_status_ = PlanStatus::NoPlan;
  reported_fault_ = -1;
  ever_active_ = false;
  hold_set_ = false;
  tracked_ = false;
  stand_set_ = false;
  last_plan_ns_ = 0;
  for (auto& r : releases_) r.Reset();
  release_sent_.assign(releases_.size(), 0);
}

void WbcComponent::OnCleanup() {
  grasp_pub_.reset();
  releases_.clear();
  cmd_pub_.reset();
  state_sub_.reset();
  plan_sub_.reset();
  adapter_.reset();
  wbc_.reset();
  model_.reset();
}

void WbcComponent::SetFault(WbcFault fault, const char* detail) {
  fault_detail_.store(detail, std::memory_order_release);
  fault_.store(static_cast<int>(fault), std::memory_order_release);
  // On ComponentStatus (error_code 900 + WbcFault, last_error the detail) while the loop keeps commanding.
  if (fault == WbcFault::kNone) ReportFault(0, nullptr);
  else ReportFault(kFaultCodeBase + static_cast<int>(fault), detail);
  if (static_cast<int>(fault) != reported_fault_) {  // one line per change (no allocation: unbuffered stderr)
    reported_fault_ = static_cast<int>(fault);
    if (fault == WbcFault::kNone)
      std::fprintf(stderr, "[%s] wbc: fault cleared, command active\n", Name().c_str());
    else
      std::fprintf(stderr, "[%s] wbc fault: %s: %s\n", Name().c_str(), ToString(fault), detail);
  }
}

void WbcComponent::FillDamping(bool have_q) {
  for (int j = 0; j < kNumJoints; ++j) {
    out_.mode()[j] = msg::JOINT_MODE_DAMPING;
    out_.q_des()[j] = have_q ? q_(7 + j) : 0.0;
    out_.qd_des()[j] = 0.0;
    out_.tau_ff()[j] = 0.0;
    out_.kp()[j] = 0.0;
    out_.kd()[j] = damping_kd_;
  }
  damping_cycles_.fetch_add(1, std::memory_order_relaxed);
}

void WbcComponent::FillStartupHold() {
  if (ever_active_ || hold_kp_ <= 0.0) return FillDamping(true);
  if (!hold_set_) {  // the joints where the robot stands when the WBC starts
    hold_q_ = q_.tail(kNumJoints);
    hold_set_ = true;
  }
  FillJointHold(hold_q_);
  damping_cycles_.fetch_add(1, std::memory_order_relaxed);
}

void WbcComponent::FillStand() {
  if (hold_kp_ <= 0.0) return FillDamping(true);
  if (!stand_set_) {  // where the robot stands when the planner is lost
    stand_q_ = q_.tail(kNumJoints);
    stand_set_ = true;
  }
  FillJointHold(stand_q_);
  stand_cycles_.fetch_add(1, std::memory_order_relaxed);
}

void WbcComponent::FillJointHold(const Eigen::VectorXd& q_hold) {
  for (int j = 0; j < kNumJoints; ++j) {
    out_.mode()[j] = msg::JOINT_MODE_ACTIVE;
    out_.q_des()[j] = q_hold(j);
    out_.qd_des()[j] = 0.0;
    out_.tau_ff()[j] = 0.0;
    out_.kp()[j] = hold_kp_;
    out_.kd()[j] = hold_kd_;
  }
}

void WbcComponent::FillActive() {
  ever_active_ = true;
  tracked_ = true;
  stand_set_ = false;
  for (int j = 0; j < kNumJoints; ++j) {
    out_.mode()[j] = msg::JOINT_MODE_ACTIVE;
    out_.q_des()[j] = cmd_.q_des(j);
    out_.qd_des()[j] = cmd_.qd_des(j);
    out_.tau_ff()[j] = cmd_.tau_ff(j);
    out_.kp()[j] = cmd_.kp(j);
    out_.kd()[j] = cmd_.kd(j);
  }
  active_cycles_.fetch_add(1, std::memory_order_relaxed);
}

runtime::StepStatus WbcComponent::Step(const runtime::StepContext& step) {
  runtime::FillHeader(out_.header(), step.now_ns, published_, "base");
  auto publish = [&]() {
    ++published_;
    return cmd_pub_->Publish(out_) ? runtime::StepStatus::Ok()
                                   : runtime::StepStatus::Error(1, "JointCommand publish refused");
  };
  // Robot state: present, fresh (steady clock of arrival), valid and finite.
  const uint64_t state_count = state_sub_->Count();
  if (state_count == 0 || !state_sub_->Latest(robot_)) {
    SetFault(WbcFault::kNoState, "no RobotState received yet");
    FillDamping(false);
    return publish();
  }
  if (state_count != last_state_count_) {
    last_state_count_ = state_count;
    last_state_ns_ = step.now_ns;
  }
  const auto& r = robot_;
  const bool finite = Finite(r.base_position()) && Finite(r.base_orientation()) &&
                      Finite(r.base_linear_velocity()) && Finite(r.base_angular_velocity()) && Finite(r.q()) &&
                      Finite(r.qd());
  if (finite) {
    for (int i = 0; i < 3; ++i) {
      q_(i) = r.base_position()[i];
      v_(i) = r.base_linear_velocity()[i];
      v_(3 + i) = r.base_angular_velocity()[i];
    }
    for (int i = 0; i < 4; ++i) q_(3 + i) = r.base_orientation()[i];  // (x, y, z, w) as in q
    for (int j = 0; j < kNumJoints; ++j) {
      q_(7 + j) = r.q()[j];
      v_(6 + j) = r.qd()[j];
    }
  }
  if (!r.valid() || !finite) {
    SetFault(WbcFault::kInvalidState, !r.valid() ? "RobotState.valid is false" : "RobotState has a non-finite value");
    if (finite) FillStartupHold();  // the estimator converging at start-up (damping once the WBC has been active)
    else FillDamping(false);
    return publish();
  }
  const bool too_old = state_max_age_ns_ > 0 && step.now_ns > r.header().stamp_ns() + state_max_age_ns_;
  if (step.now_ns > last_state_ns_ + state_timeout_ns_ || too_old) {
    SetFault(WbcFault::kStaleState, too_old ? "RobotState older than state_max_age_s"
                                            : "no new RobotState within state_timeout_s");
    FillDamping(true);
    return publish();
  }
  // Plan: validated once per new sample.
  const uint64_t plan_count = plan_sub_->Count();
  bool new_plan = false;
  if (plan_count != last_plan_count_ && plan_sub_->Latest(plan_)) {
    new_plan = true;
    last_plan_count_ = plan_count;
    last_plan_ns_ = step.now_ns;
    plans_received_.fetch_add(1, std::memory_order_relaxed);
    plan_status_ = adapter_->Validate(ViewOf(plan_));
  }
  if (plan_status_ == PlanStatus::NoPlan) {
    SetFault(WbcFault::kNoPlan, "no MpcPlan received yet");
    FillStartupHold();
    return publish();
  }
  if (plan_status_ != PlanStatus::Ok) {
    SetFault(WbcFault::kInvalidPlan, adapter_->reason());
    FillDamping(true);
    return publish();
  }
  // Planner lost after tracking: the last plan is held for plan_hold_s, then the robot stands until a new plan.
  if (tracked_ && step.now_ns > last_plan_ns_ + plan_hold_ns_) {
    SetFault(WbcFault::kPlanLost, "no new MpcPlan within plan_hold_s: standing (joint PD) until a new plan");
    FillStand();
    return publish();
  }
  const PlanStatus eval = adapter_->Evaluate(ViewOf(plan_), step.now_ns, &q_, &v_, ref_);
  if (eval != PlanStatus::Ok) {
    SetFault(eval == PlanStatus::NonFinite ? WbcFault::kInvalidPlan : WbcFault::kStalePlan, adapter_->reason());
    FillDamping(true);
    return publish();
  }
  UpdateReleases(step, new_plan);
  const WbcStatus status = wbc_->Update(q_, v_, ref_, cmd_);
  switch (status) {
    case WbcStatus::Ok:
      SetFault(WbcFault::kNone, "");
      FillActive();
      break;
    case WbcStatus::HoldingLast:
      SetFault(WbcFault::kWbcHolding, "WBC solve failed, last good command held");
      FillActive();
      break;
    case WbcStatus::RejectedInput:
      SetFault(WbcFault::kWbcRejected, wbc_->rejection_reason());
      FillDamping(true);
      break;
    case WbcStatus::Fault:
      SetFault(WbcFault::kWbcFault, "WBC failed max_consecutive_failures solves in a row");
      FillDamping(true);
      break;
  }
  return publish();
}

void WbcComponent::UpdateReleases(const runtime::StepContext& step, bool new_plan) {
  const PlanView view = ViewOf(plan_);
  for (size_t i = 0; i < releases_.size(); ++i) {
    const bool first = !release_sent_[i] && releases_[i].Update(view, step.now_ns, q_, v_);
    if (first) {
      release_sent_[i] = 1;
      const ReleaseObservation& o = releases_[i].observation();
      std::fprintf(stderr, "[%s] release of '%s' (%.3f s before the planned release; landing error %.3f m)\n",
                   Name().c_str(), release_names_[i].c_str(),
                   o.planned_time_s - (static_cast<double>(step.now_ns) - static_cast<double>(plan_.t0_ns())) * 1e-9,
                   o.landing_error_m);
    }
    if (!release_sent_[i] || !(first || new_plan)) continue;  // repeated with every new plan (receivers ignore repeats)
    runtime::FillHeader(grasp_.header(), step.now_ns, grasp_seq_++, "world");
    grasp_.object_id(static_cast<uint32_t>(releases_[i].config().object));
    grasp_.name().fill('\0');
    std::memcpy(grasp_.name().data(), release_names_[i].data(), release_names_[i].size());
    grasp_.frame().fill('\0');
    std::memcpy(grasp_.frame().data(), releases_[i].config().frame.data(),
                std::min(releases_[i].config().frame.size(), grasp_.frame().size() - 1));
    grasp_.state(msg::GRASP_RELEASED);
    if (!grasp_pub_->Publish(grasp_)) release_sent_[i] = 0;  // again next cycle (a Step error would stop the loop)
  }
}

}  // namespace alma::wbc
