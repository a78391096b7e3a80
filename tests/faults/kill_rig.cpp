#include "kill_rig.hpp"

#include "alma/joint_driver/joint_driver_component.hpp"
#include "alma/joint_driver/joint_inertia.hpp"
#include "alma/joint_driver/limits.hpp"
#include "alma/model/model.hpp"
#include "alma/planner/scenario.hpp"
#include "alma/scenario/stack.hpp"

#include <unistd.h>

#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <signal.h>
#include <stdexcept>

namespace alma::faults {

namespace fs = std::filesystem;
namespace tk = runtime::testkit;
using runtime::QosProfile;

std::ostream& operator<<(std::ostream& os, CommandKind kind) { return os << ToString(kind); }

const char* ToString(CommandKind kind) {
  switch (kind) {
    case CommandKind::kNone: return "none";
    case CommandKind::kTrack: return "track";
    case CommandKind::kStand: return "stand";
    case CommandKind::kDamping: return "damping";
    case CommandKind::kOther: return "other";
  }
  return "?";
}

namespace {
constexpr std::size_t kMaxSteps = 60000;  // 60 s of simulated time

CommandKind Classify(const msg::JointCommand& c, double hold_kp) {
  bool damping = true, active = true, stand = true;
  for (std::size_t j = 0; j < msg::NUM_JOINTS; ++j) {
    damping = damping && c.mode()[j] == msg::JOINT_MODE_DAMPING;
    active = active && c.mode()[j] == msg::JOINT_MODE_ACTIVE;
    stand = stand && c.kp()[j] == hold_kp && c.tau_ff()[j] == 0.0 && c.qd_des()[j] == 0.0;
  }
  if (damping) return CommandKind::kDamping;
  if (!active) return CommandKind::kOther;
  return stand ? CommandKind::kStand : CommandKind::kTrack;  // the start-up hold looks like the stand
}

YAML::Node Seq(std::initializer_list<const char*> items) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (const char* i : items) n.push_back(i);
  return n;
}
}  // namespace

KillRig::KillRig(const RigOptions& options) : options_(options), steps_(kMaxSteps) {
  dir_ = std::string(ALMA_BINARY_DIR) + "/tests/faults_" + options.name + "_" + std::to_string(::getpid());
  fs::remove_all(dir_);
  fs::create_directories(dir_);
  tk::IsolatedDomainId();  // exported as ALMA_DOMAIN_ID to the processes
  WriteFiles();
  runtime::TransportConfig transport = tk::IsolatedTransport();
  transport.shared_memory = options_.shared_memory;
  participant_ = std::make_unique<runtime::Participant>("fault_monitor", transport);
  runtime::Participant& p = *participant_;
  ack_ = std::make_unique<runtime::Publisher<msg::SimClock>>(p, "/alma/sim/lockstep_ack", QosProfile::kState);
  clock_sub_ = std::make_unique<runtime::Subscription<msg::SimClock>>(
      p, "/alma/sim/clock", QosProfile::kStatus, [this](const msg::SimClock& c) {
        std::lock_guard<std::mutex> lock(mutex_);
        newest_ = std::max(newest_, c.step());
        ++ticks_;
        cv_.notify_all();
      });
  ack_sub_ = std::make_unique<runtime::Subscription<msg::SimClock>>(
      p, "/alma/sim/lockstep_ack", QosProfile::kState, [this](const msg::SimClock& a) {
        const std::string name(a.header().frame_id().data(), strnlen(a.header().frame_id().data(), 24));
        std::lock_guard<std::mutex> lock(mutex_);
        auto& n = answered_[name];
        n = std::max<std::uint64_t>(n, a.step() + 1);
        cv_.notify_all();
      });
  truth_sub_ = std::make_unique<runtime::Subscription<msg::RobotState>>(
      p, "/alma/sim/truth/robot", QosProfile::kState, [this](const msg::RobotState& r) {
        std::lock_guard<std::mutex> lock(mutex_);
        StepRecord& s = At(r.header().seq());
        s.truth = true;
        s.base_z = r.base_position()[2];
        for (std::size_t j = 0; j < msg::NUM_JOINTS; ++j) s.tau[j] = r.tau()[j];
        cv_.notify_all();
      });
  joint_sub_ = std::make_unique<runtime::Subscription<msg::JointState>>(
      p, "/alma/joint_state", QosProfile::kSensor, [this](const msg::JointState& js) {
        std::lock_guard<std::mutex> lock(mutex_);
        StepRecord& s = At(StepOf(js.header().stamp_ns()));
        s.joint_state = true;
        bool all = true;
        for (std::size_t j = 0; j < msg::NUM_JOINTS; ++j) {
          s.qd[j] = js.qd()[j];
          all = all && (js.fault()[j] & joint_driver::kFaultCommandTimeout);
        }
        s.watchdog = all;
        cv_.notify_all();
      });
  command_sub_ = std::make_unique<runtime::Subscription<msg::JointCommand>>(
      p, "/alma/joint_command", QosProfile::kCommand, [this](const msg::JointCommand& c) {
        std::lock_guard<std::mutex> lock(mutex_);
        At(StepOf(c.header().stamp_ns())).command = Classify(c, hold_kp_);
      });
  state_sub_ = std::make_unique<runtime::Subscription<msg::RobotState>>(
      p, "/alma/robot_state", QosProfile::kState, [this](const msg::RobotState& r) {
        std::lock_guard<std::mutex> lock(mutex_);
        const std::uint64_t k = StepOf(r.header().stamp_ns());
        At(k).robot_state = true;
        last_robot_state_ = std::max(last_robot_state_, k);
      });
  plan_sub_ = std::make_unique<runtime::Subscription<msg::MpcPlan>>(
      p, "/alma/mpc_plan", QosProfile::kPlan, [this](const msg::MpcPlan& m) {
        std::lock_guard<std::mutex> lock(mutex_);
        plans_.push_back(StepOf(m.t0_ns()));
      });
  status_sub_ = std::make_unique<runtime::Subscription<msg::ComponentStatus>>(
      p, runtime::kComponentStatusTopic, QosProfile::kStatus, [this](const msg::ComponentStatus& s) {
        const std::string name = s.name().to_string();
        std::lock_guard<std::mutex> lock(mutex_);
        const int code = static_cast<int>(s.error_code());
        auto it = last_code_.find(name);
        if (it == last_code_.end() || it->second != code) {
          last_code_[name] = code;
          status_[name].push_back({newest_, code, s.last_error().to_string()});
        }
        cv_.notify_all();
      });
  ack_thread_ = std::thread([this] { AckLoop(); });
}

KillRig::~KillRig() {
  children_.clear();  // SIGTERM, clean exits
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    cv_.notify_all();
  }
  if (ack_thread_.joinable()) ack_thread_.join();
  status_sub_.reset();
  plan_sub_.reset();
  state_sub_.reset();
  command_sub_.reset();
  joint_sub_.reset();
  truth_sub_.reset();
  ack_sub_.reset();
  clock_sub_.reset();
  ack_.reset();
  participant_.reset();
}

void KillRig::WriteFiles() {
  const planner::Scenario s = planner::LoadScenario("stand_still", {});
  const scenario::StackSettings settings = scenario::ReadStackSettings(s);
  const model::Model model = model::Model::FromUrdfFile(s.planner.urdf_path, model::ModelOptions::AlmaC());
  const std::string world_file = dir_ + "/world.yaml";
  {
    std::ofstream w(world_file);
    w << scenario::MakeWorld(s, scenario::ResolvedConfig(s, model), settings) << "\n";
  }
  // The scenario's own launch (sim + joint_driver | estimator + planner + wbc), split into one process per
  // controller, with the fault-handling settings.
  const YAML::Node generated = scenario::MakeLaunch(s, {}, world_file, settings);
  YAML::Node launch;
  // Fast DDS 2.9's shared-memory transport does not survive a SIGKILL and restart (docs/deploy.md): UDP loopback.
  launch["transport"]["shared_memory"] = options_.shared_memory;
  YAML::Node sim_process = generated["processes"][0];
  for (auto c : sim_process["components"]) {
    YAML::Node p = c["params"];
    if (c["name"].as<std::string>() == "sim") {
      p["lockstep_participants"] = Seq({"estimator", "planner", "wbc", "monitor"});
      YAML::Node periods(YAML::NodeType::Sequence);
      for (int i = 0; i < 4; ++i) periods.push_back(1);
      p["lockstep_periods"] = periods;
      p["lockstep_keep"] = Seq({"monitor"});
      p["lockstep_drop_timeout_s"] = options_.drop_timeout_s;
      p["lockstep_timeout_s"] = 0.5;  // a sample lost at start-up (discovery) is re-sent soon
      p["duration_s"] = 0.0;          // the test ends the run
    } else if (c["name"].as<std::string>() == "joint_driver") {
      p["command_timeout_cycles"] = options_.command_timeout_cycles;
      if (p["kd_damping"]) kd_damping_ = p["kd_damping"].as<double>();
      joint_driver::JointLawConfig limits =
          joint_driver::LimitsFromUrdf(p["urdf"].as<std::string>(), joint_driver::AlmaJointNames(), kd_damping_);
      if (p["velocity_limit_gain"]) limits.velocity_limit_gain = p["velocity_limit_gain"].as<double>();
      // The driver's stable PD (backend sim, joint_law.hpp): the same period and URDF inertias.
      const double period = p["sim.stable_pd_period_s"] ? p["sim.stable_pd_period_s"].as<double>() : 0.001;
      if (period > 0.0) {
        limits.period_s = period;
        limits.inertia = joint_driver::JointInertiasFromUrdf(p["urdf"].as<std::string>(), joint_driver::AlmaJointNames());
      }
      if (p["tau_max"] || p["qd_max"]) throw std::runtime_error("kill rig: explicit driver limits not supported");
      law_ = std::make_unique<joint_driver::JointLaw>(limits);
    }
  }
  launch["processes"].push_back(sim_process);
  for (auto c : generated["processes"][1]["components"]) {
    const std::string name = c["name"].as<std::string>();
    if (name == "wbc") {
      c["params"]["plan_hold_s"] = options_.plan_hold_s;
      c["params"]["state_max_age_s"] = options_.state_max_age_s;
      c["params"]["rate_hz"] = options_.wbc_rate_hz;
      if (c["params"]["startup_hold_kp"]) hold_kp_ = c["params"]["startup_hold_kp"].as<double>();
    }
    YAML::Node process;
    process["name"] = name;
    process["components"].push_back(c);
    launch["processes"].push_back(process);
  }
  launch_file_ = dir_ + "/launch.yaml";
  std::ofstream l(launch_file_);
  l << "# kill test " << options_.name << ": stand_still split into one process per component group\n"
    << launch << "\n";
  if (!l) throw std::runtime_error("cannot write " + launch_file_);
  l.close();
  std::string out;
  if (tk::RunCommand({tk::AlmaExecutable(), "launch", launch_file_, "--check"}, &out) != 0)
    throw std::runtime_error("generated launch file is invalid:\n" + out);
}

void KillRig::StartAll() {
  for (const char* p : {"estimator", "planner", "wbc", "sim"}) Start(p);
}

void KillRig::Start(const std::string& process) {
  const int n = ++starts_[process];
  std::vector<std::string> argv{tk::AlmaExecutable(), "launch", launch_file_, "--process", process};
  // If this test process dies, its stack goes with it (util-linux setpriv: SIGTERM when the parent exits).
  if (fs::exists("/usr/bin/setpriv")) argv.insert(argv.begin(), {"/usr/bin/setpriv", "--pdeathsig", "TERM", "--"});
  children_[process] = std::make_unique<tk::ChildProcess>(argv, dir_ + "/" + process + "." + std::to_string(n) + ".log");
}

int KillRig::Kill(const std::string& process) {
  auto& child = children_.at(process);
  child->Signal(SIGKILL);
  const int rc = child->Wait(std::chrono::seconds(20));
  children_.erase(process);
  return rc;
}

void KillRig::RunUntil(std::uint64_t step) {
  std::lock_guard<std::mutex> lock(mutex_);
  run_until_ = step;
  cv_.notify_all();
}

std::uint64_t KillRig::RunPacedUntil(std::uint64_t from, std::uint64_t max_steps,
                                     const std::function<bool()>& recovered) {
  for (std::uint64_t k = from; k < from + max_steps; ++k) {
    if (recovered()) return k;
    RunUntil(k + 1);
    if (!WaitHolding(k + 1)) return 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(k < from + 20 ? 10 : 100));
  }
  return recovered() ? from + max_steps : 0;
}

bool KillRig::RunRealTime(std::uint64_t from, std::uint64_t to) {
  for (std::uint64_t k = from; k < to; ++k) {
    RunUntil(k + 1);
    if (!WaitHolding(k + 1)) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

bool KillRig::WaitHolding(std::uint64_t step, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  return cv_.wait_for(lock, timeout, [&] { return holding_ == step; });
}

bool KillRig::WaitAnswered(const std::string& process, std::uint64_t step, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  return cv_.wait_for(lock, timeout, [&] {
    auto it = answered_.find(process);
    return it != answered_.end() && it->second > step;
  });
}

bool KillRig::WaitStatus(const std::string& component, int code, std::uint64_t since_step,
                         std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  return cv_.wait_for(lock, timeout, [&] {
    for (const auto& e : status_[component])
      if (e.step >= since_step && e.code == code) return true;
    return false;
  });
}

void KillRig::AckLoop() {
  std::uint64_t seen = 0;
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_) {
    cv_.wait_for(lock, std::chrono::milliseconds(50), [&] { return stop_ || ticks_ != seen; });
    if (stop_ || ticks_ == seen) continue;
    seen = ticks_;
    const std::uint64_t k = newest_;
    // This step's truth and the driver's JointState (best effort: a lost sample is recorded as missing).
    cv_.wait_for(lock, std::chrono::seconds(2), [&] { return stop_ || (At(k).truth && At(k).joint_state); });
    holding_ = k;
    cv_.notify_all();
    cv_.wait(lock, [&] { return stop_ || run_until_ > k; });
    holding_ = ~0ull;
    if (stop_) break;
    msg::SimClock a{};
    runtime::FillHeader(a.header(), static_cast<std::uint64_t>(std::llround(k * kDt * 1e9)), k, "monitor");
    a.step(k);
    a.step_size(kDt);
    lock.unlock();  // the process's own ack subscription may be served on this thread
    ack_->Publish(a);
    lock.lock();
  }
}

StepRecord& KillRig::At(std::uint64_t step) { return steps_[std::min<std::uint64_t>(step, kMaxSteps - 1)]; }

std::uint64_t KillRig::StepOf(std::uint64_t stamp_ns) const {
  return static_cast<std::uint64_t>(std::llround(static_cast<double>(stamp_ns) * 1e-9 / kDt));
}

StepRecord KillRig::Record(std::uint64_t step) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return steps_[std::min<std::uint64_t>(step, kMaxSteps - 1)];
}

std::vector<std::uint64_t> KillRig::PlanSteps() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return plans_;
}

std::uint64_t KillRig::LastRobotStateStep() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_robot_state_;
}

std::vector<StatusEvent> KillRig::StatusEvents(const std::string& component) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = status_.find(component);
  return it == status_.end() ? std::vector<StatusEvent>{} : it->second;
}

std::uint64_t KillRig::Newest() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return newest_;
}

double KillRig::DampingResidual(std::uint64_t step) const {
  const StepRecord now = Record(step), next = Record(step + 1);
  if (!now.joint_state || !next.truth) return std::numeric_limits<double>::quiet_NaN();
  const int n = static_cast<int>(msg::NUM_JOINTS);
  joint_driver::JointTarget damping(n);
  damping.SetMode(joint_driver::JointMode::kDamping);
  Eigen::VectorXd qd(n), tau(n);
  for (int j = 0; j < n; ++j) qd[j] = now.qd[j];
  std::uint16_t faults[msg::NUM_JOINTS];
  law_->Compute(damping, Eigen::VectorXd::Zero(n), qd, tau, faults);  // damping does not use q
  double worst = 0.0;
  for (int j = 0; j < n; ++j) worst = std::max(worst, std::abs(next.tau[j] - tau[j]));
  return worst;
}

bool KillRig::DampingAt(std::uint64_t step) const {
  const double r = DampingResidual(step);
  return std::isfinite(r) && r < 1e-6;  // the law's damping torque exactly (no torque limit reached)
}

std::string KillRig::LogTail(const std::string& process, int lines) const {
  std::string out;
  for (int n = 1; n <= 9; ++n) {
    std::ifstream f(dir_ + "/" + process + "." + std::to_string(n) + ".log");
    if (!f) break;
    std::deque<std::string> tail;
    for (std::string line; std::getline(f, line);) {
      tail.push_back(line);
      if (static_cast<int>(tail.size()) > lines) tail.pop_front();
    }
    out += "--- " + process + " start " + std::to_string(n) + "\n";
    for (const auto& l : tail) out += l + "\n";
  }
  return out;
}

}  // namespace alma::faults
