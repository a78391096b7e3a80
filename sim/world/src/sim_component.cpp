#include "alma/sim/sim_component.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace alma::sim {

namespace {
constexpr std::size_t kNameLen = 24;
void CopyName(char* dst, const char* src) {
  std::strncpy(dst, src, kNameLen - 1);
  dst[kNameLen - 1] = '\0';
}
}  // namespace

SimComponent::~SimComponent() {
  stop_.store(true);
  answered_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void SimComponent::DeclareParams(runtime::ParamSchema& s) {
  s.String("world").Required().Doc("world YAML (docs/sim.md); relative paths: current directory, then the params file");
  s.String("mode").Default("realtime").OneOf({"realtime", "lockstep"}).Doc("stepping mode (docs/sim.md)");
  s.Double("real_time_factor").Default(1.0).Range(0.01, 1000.0).Doc("realtime mode: sim seconds per wall second");
  s.Double("duration_s").Default(0.0).Min(0.0).Doc("stop stepping after this much simulated time (0: never)");
  s.Int("truth_every_steps").Default(1).Range(1, 1000000).Doc("publish the truth topics every N steps");
  s.Bool("wait_for_driver").Default(true).Doc("lockstep: wait for the joint driver's motor torque each step");
  s.StringList("lockstep_participants").Default(runtime::ParamValue(std::vector<std::string>{}))
      .Doc("lockstep: further components answering on /alma/sim/lockstep_ack (SimClock, frame_id = name)");
  s.IntList("lockstep_periods").Default(runtime::ParamValue(std::vector<int64_t>{}))
      .Doc("lockstep: steps between answers of each participant (default 1 each)");
  s.Double("lockstep_timeout_s").Default(1.0).Range(0.001, 600.0).Doc("lockstep: re-send the step after this wait");
  s.Double("lockstep_drop_timeout_s").Default(0.0).Range(0.0, 3600.0)
      .Doc("lockstep: drop a participant that answered before and leaves a due step unanswered this long (wall "
           "clock); it is waited for again once it answers (0: never drop)");
  s.StringList("lockstep_keep").Default(runtime::ParamValue(std::vector<std::string>{}))
      .Doc("lockstep: participants that are never dropped (e.g. a test monitor)");
  s.Bool("record_trajectory").Default(false).Doc("keep every step's joint positions in memory (tests)");
  s.String("clock_topic").Default("/alma/sim/clock");
  s.String("truth_robot_topic").Default("/alma/sim/truth/robot");
  s.String("truth_objects_topic").Default("/alma/sim/truth/objects");
  s.String("ack_topic").Default("/alma/sim/lockstep_ack");
  s.String("encoders_topic").Default("/alma/sim/joint_encoders");
  s.String("imu_topic").Default("/alma/sim/imu");
  s.String("torque_topic").Default("/alma/sim/motor_torque");
  s.String("grasp_command_topic").Default("/alma/grasp_command").Doc("grasp commands (Grasp: release an object)");
  s.String("grasp_topic").Default("/alma/sim/truth/grasp").Doc("grasp state changes (Grasp, truth)");
}

void SimComponent::OnConfigure(const runtime::Params& p) {
  namespace fs = std::filesystem;
  std::string path = p.Get<std::string>("world");
  if (fs::path(path).is_relative() && !fs::exists(path)) {
    const fs::path alt = fs::path(p.Source()).parent_path() / path;
    if (fs::exists(alt)) path = alt.string();
  }
  world_ = std::make_unique<World>(LoadWorldConfig(path));
  const int n = world_->nj();
  if (n > static_cast<int>(msg::NUM_JOINTS)) {
    throw std::runtime_error(path + ": the robot has " + std::to_string(n) + " joints; messages carry at most " +
                             std::to_string(msg::NUM_JOINTS));
  }
  lockstep_ = p.Get<std::string>("mode") == "lockstep";
  rtf_target_ = p.Get<double>("real_time_factor");
  duration_s_ = p.Get<double>("duration_s");
  truth_every_ = p.Get<int>("truth_every_steps");
  wait_driver_ = p.Get<bool>("wait_for_driver");
  lockstep_timeout_s_ = p.Get<double>("lockstep_timeout_s");
  drop_timeout_s_ = p.Get<double>("lockstep_drop_timeout_s");
  record_ = p.Get<bool>("record_trajectory");
  const auto names = p.Get<std::vector<std::string>>("lockstep_participants");
  const auto periods = p.Get<std::vector<int64_t>>("lockstep_periods");
  if (!periods.empty() && periods.size() != names.size()) {
    throw std::runtime_error(p.Source() + ": key 'lockstep_periods': expected one period per lockstep participant");
  }
  const auto keep = p.Get<std::vector<std::string>>("lockstep_keep");
  for (const auto& k : keep) {
    if (std::find(names.begin(), names.end(), k) == names.end())
      throw std::runtime_error(p.Source() + ": key 'lockstep_keep': '" + k + "' is not in lockstep_participants");
  }
  ReportFault(0, nullptr);  // the text belongs to participants_
  reported_drop_ = -1;
  participants_.clear();
  for (size_t i = 0; i < names.size(); ++i) {
    const std::int64_t period = periods.empty() ? 1 : periods[i];
    if (period < 1) throw std::runtime_error(p.Source() + ": key 'lockstep_periods': periods must be >= 1");
    Participant pt;
    pt.name = names[i];
    pt.period = static_cast<std::uint64_t>(period);
    pt.keep = std::find(keep.begin(), keep.end(), names[i]) != keep.end();
    pt.drop_text = "lockstep participant '" + names[i] + "' dropped (no answer within lockstep_drop_timeout_s): "
                   "stepping without it until it answers again";
    participants_.push_back(std::move(pt));
  }
  wait_step_ = ~0ull;
  drops_.store(0);
  rejoins_.store(0);
  // Ground-truth contact flags/forces of the docs/notation.md contact frames that this robot has.
  contact_slots_.clear();
  const char* frames[] = {"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT", "ARM_EE", "ARM_ELBOW"};
  for (int i = 0; i < static_cast<int>(msg::NUM_CONTACTS); ++i) {
    // A contact within this distance of the frame counts as the frame's: 6 cm around a foot sphere or the ARM_EE
    // sphere; 12 cm around ARM_ELBOW, whose upper arm (a 4.5 cm cylinder) touches on its side near the end.
    const double radius = std::string(frames[i]) == "ARM_ELBOW" ? 0.12 : 0.06;
    if (world_->Robot().HasLink(frames[i])) contact_slots_.push_back({i, world_->AddContactFrame(frames[i], radius)});
  }
  tau_in_ = Eigen::VectorXd::Zero(n);
  tau_step_ = Eigen::VectorXd::Zero(n);
  q_.resize(world_->Robot().nq());
  v_.resize(world_->Robot().nv());
  trajectory_.clear();
  if (record_ && duration_s_ > 0.0) {
    trajectory_.reserve(static_cast<size_t>(duration_s_ / world_->Config().dt + 2) * static_cast<size_t>(n));
  }
  using runtime::QosProfile;
  clock_pub_ = std::make_unique<runtime::Publisher<msg::SimClock>>(participant(), TopicName(p.Get<std::string>("clock_topic")),
                                                                    QosProfile::kStatus);
  truth_robot_pub_ = std::make_unique<runtime::Publisher<msg::RobotState>>(
      participant(), TopicName(p.Get<std::string>("truth_robot_topic")), QosProfile::kState);
  truth_objects_pub_ = std::make_unique<runtime::Publisher<msg::ObjectState>>(
      participant(), TopicName(p.Get<std::string>("truth_objects_topic")), QosProfile::kState);
  enc_pub_ = std::make_unique<runtime::Publisher<msg::JointState>>(
      participant(), TopicName(p.Get<std::string>("encoders_topic")), QosProfile::kState);
  imu_pub_ = std::make_unique<runtime::Publisher<msg::Imu>>(participant(), TopicName(p.Get<std::string>("imu_topic")),
                                                           QosProfile::kState);
  torque_sub_ = std::make_unique<runtime::Subscription<msg::JointCommand>>(
      participant(), TopicName(p.Get<std::string>("torque_topic")), QosProfile::kState,
      [this](const msg::JointCommand& m) { OnTorque(m); });
  ack_sub_ = std::make_unique<runtime::Subscription<msg::SimClock>>(
      participant(), TopicName(p.Get<std::string>("ack_topic")), QosProfile::kState,
      [this](const msg::SimClock& m) { OnAck(m); });
  grasp_pub_ = std::make_unique<runtime::Publisher<msg::Grasp>>(
      participant(), TopicName(p.Get<std::string>("grasp_topic")), QosProfile::kStatus);
  grasp_sub_ = std::make_unique<runtime::Subscription<msg::Grasp>>(
      participant(), TopicName(p.Get<std::string>("grasp_command_topic")), QosProfile::kStatus,
      [this](const msg::Grasp& m) { OnGraspCommand(m); });
  num_pending_grasps_ = 0;
  grasp_seq_ = 0;
  grasp_error_[0] = '\0';
  last_error_printed_[0] = '\0';
  SetRate(0.0);  // own stepping thread
}

void SimComponent::OnGraspCommand(const msg::Grasp& m) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (num_pending_grasps_ >= kMaxPendingGrasps) return;  // 16 per step: more are repeats of the same decision
  PendingGrasp& g = pending_grasps_[num_pending_grasps_++];
  g.object_id = m.object_id();
  std::memcpy(g.name, m.name().data(), sizeof(g.name));
  g.name[sizeof(g.name) - 1] = '\0';
  g.state = m.state();
}

void SimComponent::PublishGrasp(int object, bool held) {
  World& w = *world_;
  runtime::FillHeader(grasp_msg_.header(), static_cast<std::uint64_t>(w.TimeNs()), grasp_seq_++, "world");
  grasp_msg_.object_id(static_cast<std::uint32_t>(object));
  CopyName(grasp_msg_.name().data(), w.Object(object).name);
  CopyName(grasp_msg_.frame().data(), held ? w.GraspFrame(object) : "");
  grasp_msg_.state(held ? msg::GRASP_HELD : msg::GRASP_RELEASED);
  grasp_pub_->Publish(grasp_msg_);
}

void SimComponent::ApplyGraspCommands() {
  int n = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    n = num_pending_grasps_;
    std::copy(pending_grasps_, pending_grasps_ + n, applying_);
    num_pending_grasps_ = 0;
  }
  World& w = *world_;
  for (int i = 0; i < n; ++i) {
    const PendingGrasp& g = applying_[i];
    // By name (the scenario's object id) when given, else by the world's object index (ObjectState.id here).
    const int object = g.name[0] != '\0' ? w.ObjectIndex(g.name)
                       : g.object_id < static_cast<std::uint32_t>(w.NumObjects()) ? static_cast<int>(g.object_id)
                                                                                 : -1;
    GraspStatus status = GraspStatus::kUnknownObject;
    if (g.state != msg::GRASP_RELEASED) {
      std::snprintf(grasp_error_, sizeof(grasp_error_), "grasp command for '%s' (id %u): state %u is not supported "
                    "(only release, GRASP_RELEASED = 0)", g.name, g.object_id, static_cast<unsigned>(g.state));
    } else {
      status = w.Release(object);
      if (status == GraspStatus::kReleased) {
        std::fprintf(stderr, "[%s] grasp: released '%s' at t = %.3f s\n", Name().c_str(), w.Object(object).name, w.Time());
        PublishGrasp(object, false);
        continue;
      }
      if (status == GraspStatus::kAlreadyReleased) continue;  // the planner repeats its decision
      std::snprintf(grasp_error_, sizeof(grasp_error_), "grasp command: cannot release '%s' (id %u): %s", g.name,
                    g.object_id, ToString(status));
    }
    if (std::strcmp(grasp_error_, last_error_printed_) != 0) {  // once per distinct error, not at the command rate
      std::fprintf(stderr, "[%s] %s\n", Name().c_str(), grasp_error_);
      std::memcpy(last_error_printed_, grasp_error_, sizeof(grasp_error_));
      ReportFault(kGraspCommandFaultCode, last_error_printed_);
    }
  }
}

void SimComponent::OnTorque(const msg::JointCommand& m) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::uint64_t answered = m.header().seq() + 1;
    if (lockstep_ && answered <= driver_answered_) return;  // a duplicate answer
    driver_answered_ = std::max(driver_answered_, answered);
    for (int j = 0; j < tau_in_.size(); ++j) {
      tau_in_[j] = m.mode()[j] == msg::JOINT_MODE_DISABLED ? 0.0 : m.tau_ff()[j];
    }
  }
  answered_cv_.notify_all();
}

void SimComponent::OnAck(const msg::SimClock& m) {
  const char* name = m.header().frame_id().data();  // NUL-terminated (no allocation on the receive thread)
  const std::size_t len = strnlen(name, m.header().frame_id().size());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& pt : participants_) {
      if (pt.name.size() == len && std::strncmp(pt.name.c_str(), name, len) == 0) {
        pt.answered = std::max<std::uint64_t>(pt.answered, m.step() + 1);
        if (pt.dropped) {  // back (e.g. a restarted process): waited for again, its drop timer restarts
          pt.dropped = false;
          pt.rejoined = true;
          wait_start_ = std::chrono::steady_clock::now();
        }
      }
    }
  }
  answered_cv_.notify_all();
}

void SimComponent::OnActivate() {
  stop_.store(false);
  finished_.store(false);
  thread_ = std::thread([this] { Run(); });
}

void SimComponent::OnDeactivate() {
  stop_.store(true);
  answered_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void SimComponent::OnCleanup() {
  OnDeactivate();
  ReportFault(0, nullptr);
  reported_drop_ = -1;
  torque_sub_.reset();
  ack_sub_.reset();
  grasp_sub_.reset();
  grasp_pub_.reset();
  clock_pub_.reset();
  truth_robot_pub_.reset();
  truth_objects_pub_.reset();
  enc_pub_.reset();
  imu_pub_.reset();
  world_.reset();
}

bool SimComponent::WaitForAnswers(std::uint64_t step) {
  using Clock = std::chrono::steady_clock;
  const auto timeout = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(lockstep_timeout_s_));
  const auto drop_after = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(drop_timeout_s_));
  {  // 1. the joint driver's motor torque for step k
    std::unique_lock<std::mutex> lock(mutex_);
    const bool ok = answered_cv_.wait_for(lock, timeout, [&] {
      return stop_.load() || !wait_driver_ || driver_answered_ > step;
    });
    if (!ok || stop_.load()) return false;
  }
  // 2. the clock tick of step k: every sensor sample of step k and the driver's JointState(k) are out, so
  // participants stepped by the tick see the complete step (docs/sim.md, lockstep).
  PublishClock();
  std::unique_lock<std::mutex> lock(mutex_);
  if (step != wait_step_) {  // the drop timer runs from the first tick of this step, across re-sends
    wait_step_ = step;
    wait_start_ = Clock::now();
  }
  auto due = [&](const Participant& pt) { return !pt.dropped && step % pt.period == 0 && pt.answered <= step; };
  auto done = [&] {
    if (stop_.load()) return true;
    for (const auto& pt : participants_) {
      if (due(pt)) return false;
    }
    return true;
  };
  // Droppable: answered before (a participant that never answered is waited for: the start of the stack).
  auto droppable = [&] {
    if (drop_timeout_s_ <= 0.0) return false;
    for (const auto& pt : participants_) {
      if (due(pt) && !pt.keep && pt.answered > 0) return true;
    }
    return false;
  };
  const auto resend_at = Clock::now() + timeout;
  bool ok = false;
  for (;;) {
    const bool can_drop = droppable();
    const auto drop_at = wait_start_ + drop_after;
    if (answered_cv_.wait_until(lock, can_drop ? std::min(resend_at, drop_at) : resend_at, done)) {
      ok = true;
      break;
    }
    const auto now = Clock::now();
    if (can_drop && now >= wait_start_ + drop_after) {
      DropOverdue(step, std::chrono::duration<double>(now - wait_start_).count());
      continue;
    }
    if (now >= resend_at) break;  // else the drop timer was restarted by a rejoin: wait again
  }
  ReportParticipants(step);
  if (ok && !stop_.load()) tau_step_ = tau_in_;
  return ok && !stop_.load();
}

void SimComponent::DropOverdue(std::uint64_t step, double waited_s) {
  for (auto& pt : participants_) {
    if (pt.dropped || pt.keep || pt.answered == 0 || step % pt.period != 0 || pt.answered > step) continue;
    pt.dropped = true;
    pt.rejoined = false;
    drops_.fetch_add(1);
    std::fprintf(stderr, "[%s] lockstep: participant '%s' dropped at step %llu (no answer for %.2f s): stepping "
                 "without it\n", Name().c_str(), pt.name.c_str(), static_cast<unsigned long long>(step), waited_s);
  }
}

void SimComponent::ReportParticipants(std::uint64_t step) {
  int first_dropped = -1;
  for (size_t i = 0; i < participants_.size(); ++i) {
    Participant& pt = participants_[i];
    if (pt.rejoined) {
      pt.rejoined = false;
      rejoins_.fetch_add(1);
      std::fprintf(stderr, "[%s] lockstep: participant '%s' answers again (step %llu): waited for again\n",
                   Name().c_str(), pt.name.c_str(), static_cast<unsigned long long>(step));
    }
    if (pt.dropped && first_dropped < 0) first_dropped = static_cast<int>(i);
  }
  if (first_dropped != reported_drop_) {  // on ComponentStatus while the sim keeps stepping
    reported_drop_ = first_dropped;
    if (first_dropped < 0) ReportFault(0, nullptr);
    else ReportFault(kLockstepDropFaultCode, participants_[first_dropped].drop_text.c_str());
  }
}

int SimComponent::DroppedParticipants() {
  std::lock_guard<std::mutex> lock(mutex_);
  int n = 0;
  for (const auto& pt : participants_) n += pt.dropped ? 1 : 0;
  return n;
}

void SimComponent::PublishClock() {
  World& w = *world_;
  const std::uint64_t step = w.StepCount();
  const std::uint64_t t_ns = static_cast<std::uint64_t>(w.TimeNs());
  runtime::FillHeader(clock_.header(), t_ns, step, "world");
  clock_.sim_time_ns(t_ns);
  clock_.step(step);
  clock_.step_size(w.Config().dt);
  clock_.real_time_factor(rtf_.load());
  clock_.paused(false);
  clock_pub_->Publish(clock_);
}

void SimComponent::Publish() {
  World& w = *world_;
  const std::uint64_t step = w.StepCount();
  const std::uint64_t t_ns = static_cast<std::uint64_t>(w.TimeNs());
  if (step % static_cast<std::uint64_t>(truth_every_) == 0) {
    w.RobotState(q_, v_);
    runtime::FillHeader(truth_robot_.header(), t_ns, step, "world");
    const bool floating = w.Robot().FloatingBase();
    for (int i = 0; i < 3; ++i) {
      truth_robot_.base_position()[i] = floating ? q_[i] : 0.0;
      truth_robot_.base_linear_velocity()[i] = floating ? v_[i] : 0.0;
      truth_robot_.base_angular_velocity()[i] = floating ? v_[3 + i] : 0.0;
    }
    for (int i = 0; i < 4; ++i) truth_robot_.base_orientation()[i] = floating ? q_[3 + i] : (i == 3 ? 1.0 : 0.0);
    const int oq = floating ? 7 : 0, ov = floating ? 6 : 0;
    for (int j = 0; j < w.nj(); ++j) {
      truth_robot_.q()[j] = q_[oq + j];
      truth_robot_.qd()[j] = v_[ov + j];
      truth_robot_.tau()[j] = w.AppliedTorques()[j];
    }
    for (size_t i = 0; i < msg::NUM_CONTACTS; ++i) truth_robot_.contact()[i] = false;
    for (size_t i = 0; i < 3 * msg::NUM_CONTACTS; ++i) truth_robot_.contact_force()[i] = 0.0;
    for (const auto& [slot, frame] : contact_slots_) {
      truth_robot_.contact()[slot] = w.FrameInContact(frame);
      for (int k = 0; k < 3; ++k) truth_robot_.contact_force()[3 * slot + k] = w.FrameContactForce(frame)[k];
    }
    truth_robot_.valid(true);
    truth_robot_pub_->Publish(truth_robot_);
    runtime::FillHeader(truth_objects_.header(), t_ns, step, "world");
    const int count = std::min<int>(w.NumObjects(), static_cast<int>(msg::MAX_OBJECTS));
    truth_objects_.count(static_cast<std::uint32_t>(count));
    for (int i = 0; i < count; ++i) {
      const ObjectTruth o = w.Object(i);
      msg::ObjectEntry& e = truth_objects_.objects()[i];
      e.id(static_cast<std::uint32_t>(i));
      e.kind(o.kind == ObjectTruth::Kind::kDoor   ? msg::OBJECT_KIND_DOOR
             : o.kind == ObjectTruth::Kind::kBall ? msg::OBJECT_KIND_BALL
                                                   : msg::OBJECT_KIND_BOX);
      CopyName(e.name().data(), o.name);
      // Ball: a point mass, q = position, v = linear velocity (ObjectState.idl).
      const int nq = o.kind == ObjectTruth::Kind::kBall ? 3 : o.nq;
      const int nv = o.kind == ObjectTruth::Kind::kBall ? 3 : o.nv;
      e.nq(static_cast<std::uint32_t>(nq));
      e.nv(static_cast<std::uint32_t>(nv));
      for (int k = 0; k < static_cast<int>(msg::MAX_OBJECT_DOF); ++k) {
        e.q()[k] = k < nq ? o.q[k] : 0.0;
        e.v()[k] = k < nv ? o.v[k] : 0.0;
      }
      e.estimated(false);
    }
    truth_objects_pub_->Publish(truth_objects_);
  }
  // Sensors for the joint driver: IMU first, the encoders last (they trigger the driver's answer).
  const ImuReading& imu = w.Imu();
  runtime::FillHeader(imu_.header(), t_ns, step, "base");
  imu_.orientation()[0] = imu.orientation.x();
  imu_.orientation()[1] = imu.orientation.y();
  imu_.orientation()[2] = imu.orientation.z();
  imu_.orientation()[3] = imu.orientation.w();
  for (int i = 0; i < 3; ++i) {
    imu_.angular_velocity()[i] = imu.angular_velocity[i];
    imu_.linear_acceleration()[i] = imu.linear_acceleration[i];
  }
  imu_.orientation_valid(true);
  imu_pub_->Publish(imu_);
  runtime::FillHeader(enc_.header(), t_ns, step, "base");
  for (int j = 0; j < static_cast<int>(msg::NUM_JOINTS); ++j) {
    const bool used = j < w.nj();
    enc_.q()[j] = used ? w.EncoderQ()[j] : 0.0;
    enc_.qd()[j] = used ? w.EncoderQd()[j] : 0.0;
    enc_.tau()[j] = used ? w.EncoderTau()[j] : 0.0;
    enc_.fault()[j] = 0;
  }
  enc_pub_->Publish(enc_);
  if (!lockstep_) PublishClock();  // lockstep: after the driver's answer (WaitForAnswers)
}

void SimComponent::Run() {
  World& w = *world_;
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const double dt = w.Config().dt;
  const std::uint64_t first = w.StepCount();
  for (int i = 0; i < w.NumObjects(); ++i)
    if (w.Held(i)) PublishGrasp(i, true);
  Publish();
  while (!stop_.load()) {
    if (duration_s_ > 0.0 && w.Time() >= duration_s_ - 0.5 * dt) {
      finished_.store(true);
      std::unique_lock<std::mutex> lock(mutex_);
      answered_cv_.wait_for(lock, std::chrono::milliseconds(50), [&] { return stop_.load(); });
      continue;
    }
    const std::uint64_t k = w.StepCount();
    if (lockstep_) {
      if (!WaitForAnswers(k)) {
        if (!stop_.load()) Publish();  // nobody answered in time: send step k again
        continue;
      }
    } else {
      const auto deadline = start + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>((k + 1 - first) * dt / rtf_target_));
      std::this_thread::sleep_until(deadline);
      std::lock_guard<std::mutex> lock(mutex_);
      tau_step_ = tau_in_;
    }
    w.SetJointTorques(tau_step_);
    ApplyGraspCommands();
    w.Step();
    if (record_) trajectory_.insert(trajectory_.end(), w.EncoderQ().data(), w.EncoderQ().data() + w.nj());
    const double wall = std::chrono::duration<double>(Clock::now() - start).count();
    if (wall > 0.0) rtf_.store((w.StepCount() - first) * dt / wall);
    steps_.fetch_add(1);
    Publish();
  }
}

}  // namespace alma::sim
