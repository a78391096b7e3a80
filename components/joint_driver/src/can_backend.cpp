#include "alma/joint_driver/can_backend.hpp"

#include <poll.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace alma::joint_driver {

namespace {
std::uint64_t SteadyNs() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}
std::string Describe(const std::string& joint, const can::BusConfig& bus, int node) {
  return joint + " (bus " + bus.name + " " + bus.interface + ", node " + std::to_string(node) + ")";
}
}  // namespace

std::uint64_t CanBackend::NowNs() const { return SteadyNs(); }

CanBackend::CanBackend(const can::CanConfig& config, const CanBackendOptions& options,
                       const std::vector<std::string>& joint_names, const JointLawConfig& limits,
                       runtime::Participant* participant)
    : config_(config), options_(options), limits_(limits) {
  const int n = static_cast<int>(joint_names.size());
  if (limits_.tau_max.size() != n || limits_.kd_damping.size() != n || limits_.qd_max.size() != n)
    throw std::invalid_argument("CAN backend: limits need one entry per joint");
  acts_.resize(static_cast<size_t>(n));
  for (int j = 0; j < n; ++j) {
    int b = 0, a = 0;
    if (!config_.Find(joint_names[static_cast<size_t>(j)], b, a))
      throw std::runtime_error(config_.source + ": no actuator for joint '" + joint_names[static_cast<size_t>(j)] +
                               "' (backend: can needs one actuator per joint)");
    const can::BusConfig& bus = config_.buses[static_cast<size_t>(b)];
    const can::ActuatorConfig& ac = bus.actuators[static_cast<size_t>(a)];
    Act& act = acts_[static_cast<size_t>(j)];
    act.bus = b;
    act.node = ac.node;
    act.joint = j;
    act.scaling = ac.scaling;
    const std::string who = Describe(ac.joint, bus, ac.node);
    act.who = who;
    if (ac.scaling.tau_max < limits_.tau_max[j])
      throw std::runtime_error(config_.source + ": actuator " + who + ": tau_max " + std::to_string(ac.scaling.tau_max) +
                               " does not cover the joint's torque limit " + std::to_string(limits_.tau_max[j]));
    if (ac.scaling.kd_max < limits_.kd_damping[j])
      throw std::runtime_error(config_.source + ": actuator " + who + ": kd_max " + std::to_string(ac.scaling.kd_max) +
                               " is below the driver's kd_damping " + std::to_string(limits_.kd_damping[j]));
    act.silent_text = "CAN actuator " + who + " stopped answering: all joints in damping";
    act.fault_text = "CAN actuator " + who + " reports a fault: all joints in damping";
  }
  for (const auto& b : config_.buses)
    for (const auto& ac : b.actuators)
      if (std::find(joint_names.begin(), joint_names.end(), ac.joint) == joint_names.end())
        throw std::runtime_error(config_.source + ": actuator of unknown joint '" + ac.joint + "' on bus " + b.name);
  for (size_t b = 0; b < config_.buses.size(); ++b) {
    buses_.push_back(can::OpenBus(config_.buses[b].interface, options_.user_prefix));
    buses_.back()->SetFilters({{can::kStatusBase, 0x780}});  // STATUS frames (+ error frames)
    bus_off_text_.push_back("CAN bus " + config_.buses[b].name + " (" + config_.buses[b].interface +
                            ") is bus-off: all joints in damping");
    by_node_.emplace_back(static_cast<size_t>(can::kMaxNodeId + 1), -1);
  }
  for (size_t j = 0; j < acts_.size(); ++j) by_node_[static_cast<size_t>(acts_[j].bus)][static_cast<size_t>(acts_[j].node)] = static_cast<int>(j);
  bus_off_.assign(buses_.size(), 0);
  joint_faults_.assign(acts_.size(), 0);
  replies_.assign(acts_.size(), 0);
  measurement_ = Measurement(n);
  scratch_ = Measurement(n);
  torque_target_ = JointTarget(n);
  torque_target_.SetMode(JointMode::kActive);
  torque_faults_.assign(acts_.size(), 0);
  prepared_.assign(acts_.size(), can::ImpedanceCommand{});
  cycle_us_.assign(1u << 16, 0.0);
  if (participant && !options_.imu_topic.empty()) {
    imu_sub_ = std::make_unique<runtime::Subscription<msg::Imu>>(*participant, options_.imu_topic, runtime::QosProfile::kState,
                                                                 [this](const msg::Imu& m) {
                                                                   std::lock_guard<std::mutex> lock(imu_mutex_);
                                                                   imu_ = m;
                                                                   have_imu_ = true;
                                                                 });
  }
  rx_thread_ = std::thread([this] { RxLoop(); });
}

CanBackend::~CanBackend() {
  running_.store(false);
  if (rx_thread_.joinable()) rx_thread_.join();
  imu_sub_.reset();
}

void CanBackend::SetListener(Listener listener, void* context) {
  std::lock_guard<std::mutex> lock(mutex_);
  listener_ = listener;
  listener_context_ = context;
}

void CanBackend::Latch(int code, const char* text) {
  if (latched_.exchange(true)) return;  // the first cause is reported
  fault_text_.store(text, std::memory_order_release);
  fault_code_.store(code, std::memory_order_release);
  std::fprintf(stderr, "joint_driver (can): %s\n", text);
}

void CanBackend::OnFrame(int bus, const can_frame& f) {
  if (f.can_id & CAN_ERR_FLAG) {
    error_frames_.fetch_add(1, std::memory_order_relaxed);
    if (f.can_id & CAN_ERR_BUSOFF) {
      bus_off_[static_cast<size_t>(bus)] = 1;
      if (cycling_.load()) Latch(kCanFaultBusOff, bus_off_text_[static_cast<size_t>(bus)].c_str());
    }
    if (f.can_id & CAN_ERR_RESTARTED) bus_off_[static_cast<size_t>(bus)] = 0;
    return;
  }
  int node = 0;
  if (can::Classify(f, &node) != can::FrameKind::kStatus) return;
  const int index = by_node_[static_cast<size_t>(bus)][static_cast<size_t>(node)];
  if (index < 0) {
    bad_frames_.fetch_add(1, std::memory_order_relaxed);  // a node we do not know
    return;
  }
  Act& a = acts_[static_cast<size_t>(index)];
  can::Status st;
  if (can::DecodeStatus(f, a.scaling, node, st) != can::CodecStatus::kOk) {
    bad_frames_.fetch_add(1, std::memory_order_relaxed);  // counts as missing for this cycle
    return;
  }
  a.status = st;
  a.have = true;
  ++replies_[static_cast<size_t>(index)];
  if (!a.fresh) {
    a.fresh = true;
    if (++fresh_count_ == 1) set_first_ns_ = NowNs();
  }
}

void CanBackend::CloseCycleLocked() {
  cycle_start_ns_ = NowNs();
  const size_t n = acts_.size();
  for (size_t j = 0; j < n; ++j) {
    Act& a = acts_[j];
    std::uint16_t f = 0;
    if (a.fresh) {
      a.missed = 0;
      if (a.status.state == can::ActuatorState::kFault || (a.status.faults & can::kLatchingFaults)) {
        Latch(kCanFaultActuator, a.fault_text.c_str());
        f |= kFaultActuatorFault;
      }
    } else {
      f |= kFaultStatusMissing;
      missing_.fetch_add(1, std::memory_order_relaxed);
      if (++a.missed >= options_.max_missed) {
        Latch(kCanFaultSilent, a.silent_text.c_str());
        f |= kFaultActuatorSilent;
      }
    }
    if (bus_off_[static_cast<size_t>(a.bus)]) f |= kFaultBusOff;
    joint_faults_[j] = f;
    measurement_.q[static_cast<Eigen::Index>(j)] = a.status.q;
    measurement_.qd[static_cast<Eigen::Index>(j)] = a.status.qd;
    measurement_.tau[static_cast<Eigen::Index>(j)] = a.status.tau;
    a.fresh = false;
  }
  fresh_count_ = 0;
  set_first_ns_ = 0;
  ++cycle_;
  // Stamp: master -> steady clock; event driven with an IMU source -> the IMU's (simulation) time, advanced by one
  // period when no new IMU sample came with this set.
  // Without an IMU source the event-driven stamp is the nominal cycle time (deterministic in cycles).
  std::uint64_t stamp = options_.master ? cycle_start_ns_ : cycle_ * static_cast<std::uint64_t>(1e9 / options_.cycle_hz);
  std::uint64_t seq = cycle_;
  {
    std::lock_guard<std::mutex> lock(imu_mutex_);
    measurement_.imu_valid = have_imu_ && imu_.orientation_valid();
    if (have_imu_) {
      std::copy(imu_.orientation().begin(), imu_.orientation().end(), measurement_.imu_orientation);
      std::copy(imu_.angular_velocity().begin(), imu_.angular_velocity().end(), measurement_.imu_angular_velocity);
      std::copy(imu_.linear_acceleration().begin(), imu_.linear_acceleration().end(), measurement_.imu_linear_acceleration);
      if (!options_.master) {
        if (imu_.header().seq() != last_imu_seq_) {
          stamp = imu_.header().stamp_ns();
          last_imu_seq_ = imu_.header().seq();
        } else {
          stamp = last_stamp_ + static_cast<std::uint64_t>(1e9 / options_.cycle_hz);
        }
        seq = imu_.header().seq();
      }
    }
  }
  last_stamp_ = stamp;
  measurement_.stamp_ns = stamp;
  measurement_.seq = seq;
  have_measurement_ = true;
  closed_.fetch_add(1, std::memory_order_relaxed);
}

bool CanBackend::Read(Measurement& out) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (options_.master) {
    if (!cycling_.load()) return false;
    CloseCycleLocked();
  }
  if (!have_measurement_) return false;
  out.stamp_ns = measurement_.stamp_ns;
  out.seq = measurement_.seq;
  out.q = measurement_.q;
  out.qd = measurement_.qd;
  out.tau = measurement_.tau;
  out.imu_valid = measurement_.imu_valid;
  std::copy(measurement_.imu_orientation, measurement_.imu_orientation + 4, out.imu_orientation);
  std::copy(measurement_.imu_angular_velocity, measurement_.imu_angular_velocity + 3, out.imu_angular_velocity);
  std::copy(measurement_.imu_linear_acceleration, measurement_.imu_linear_acceleration + 3, out.imu_linear_acceleration);
  return true;
}

void CanBackend::SendCommand(Act& a, const can::ImpedanceCommand& c) {
  can_frame f;
  if (can::EncodeCommand(a.node, a.scaling, c, f) != can::CodecStatus::kOk) return;  // checked by the caller
  const can::BusResult r = buses_[static_cast<size_t>(a.bus)]->Send(f);
  if (r == can::BusResult::kBusOff && cycling_.load()) {
    bus_off_[static_cast<size_t>(a.bus)] = 1;
    Latch(kCanFaultBusOff, bus_off_text_[static_cast<size_t>(a.bus)].c_str());
  }
}

namespace {
can::ImpedanceCommand Damping(const can::Scaling& s, double q, double kd) {
  can::ImpedanceCommand c;
  c.q = std::isfinite(q) ? std::clamp(q, s.q_min, s.q_max) : 0.5 * (s.q_min + s.q_max);  // no effect with kp = 0
  c.kd = std::min(kd, s.kd_max);
  return c;
}
}  // namespace

void CanBackend::PrepareTargets(const JointTarget& t, const Eigen::Ref<const Eigen::VectorXd>& q_meas, std::uint16_t* faults) {
  const bool safety = latched_.load(std::memory_order_acquire) || damping_out_.load(std::memory_order_acquire);
  const Eigen::Index n = static_cast<Eigen::Index>(acts_.size());
  for (Eigen::Index j = 0; j < n; ++j) {
    Act& a = acts_[static_cast<size_t>(j)];
    std::uint16_t f = static_cast<std::uint16_t>(faults[j] | joint_faults_[static_cast<size_t>(j)]);
    const double kd_damp = limits_.kd_damping[j];
    can::ImpedanceCommand c = Damping(a.scaling, q_meas[j], kd_damp);
    const JointMode mode = t.mode[static_cast<size_t>(j)];
    const bool law_says_damp = faults[j] & (kFaultBadCommand | kFaultVelocityLimited);
    if ((faults[j] & kFaultBadCommand) && !safety) {  // non-finite or negative gain: not sent
      f |= kFaultCommandRejected;
      rejected_.fetch_add(1, std::memory_order_relaxed);
    }
    if (safety) {
      f |= kFaultSafetyDamping;
    } else if (mode == JointMode::kActive && !law_says_damp) {
      can::ImpedanceCommand want{t.q_des[j], t.qd_des[j], t.kp[j], t.kd[j], t.tau_ff[j]};
      can_frame probe;
      // tau_ff within the joint's torque limit, up to kTauTolerance (a QP that saturates at the limit overshoots it
      // by its tolerance; such a value is sent as the limit); q*, qd*, kp, kd within the actuator's ranges
      // (EncodeCommand). The measured velocity is limited by the law's brake above.
      constexpr double kTauTolerance = 1e-3;  // N m
      const double tmax = limits_.tau_max[j];
      const bool within = std::abs(want.tau) <= tmax + kTauTolerance;
      if (within) want.tau = std::clamp(want.tau, -tmax, tmax);
      if (within && can::EncodeCommand(a.node, a.scaling, want, probe) == can::CodecStatus::kOk) {
        c = want;
      } else {
        f |= kFaultCommandRejected;  // never sent: damping instead
        rejected_.fetch_add(1, std::memory_order_relaxed);
      }
    } else if (mode == JointMode::kDisabled && !law_says_damp) {
      c.kd = 0.0;  // zero torque
    }
    prepared_[static_cast<size_t>(j)] = c;
    faults[j] = f;
  }
}

void CanBackend::SendPrepared() {
  for (size_t j = 0; j < acts_.size(); ++j) SendCommand(acts_[j], prepared_[j]);
  wrote_.store(true, std::memory_order_release);
  const std::uint64_t k = cycle_us_count_.fetch_add(1, std::memory_order_relaxed);
  cycle_us_[k % cycle_us_.size()] = static_cast<double>(NowNs() - cycle_start_ns_) * 1e-3;
}

bool CanBackend::Write(const Eigen::Ref<const Eigen::VectorXd>& tau, std::uint64_t) {
  for (Eigen::Index j = 0; j < tau.size() && j < torque_target_.tau_ff.size(); ++j) torque_target_.tau_ff[j] = tau[j];
  std::fill(torque_faults_.begin(), torque_faults_.end(), 0);
  WriteTargets(torque_target_, measurement_.q, torque_faults_.data());
  return !latched_.load();
}

void CanBackend::SendDampingAll() {
  for (Act& a : acts_) SendCommand(a, Damping(a.scaling, a.status.q, limits_.kd_damping[a.joint]));
}

void CanBackend::SendControlAll(can::ControlOp op) {
  for (Act& a : acts_) {
    can_frame f;
    if (can::EncodeControl(a.node, op, f) == can::CodecStatus::kOk) buses_[static_cast<size_t>(a.bus)]->Send(f);
  }
}

void CanBackend::WaitAll(const char* what, can::ControlOp op, const std::function<bool(const Act&)>& ok,
                         bool throw_on_timeout, double timeout_s) {
  std::vector<std::uint64_t> before;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    before = replies_;
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  auto last_send = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  std::vector<size_t> missing;
  for (;;) {
    if (std::chrono::steady_clock::now() - last_send > std::chrono::milliseconds(100)) {
      SendControlAll(op);  // again every 100 ms (an actuator may still be booting, a frame may be lost)
      last_send = std::chrono::steady_clock::now();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    missing.clear();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (size_t j = 0; j < acts_.size(); ++j)
        if (replies_[j] == before[j] || !ok(acts_[j])) missing.push_back(j);
    }
    if (missing.empty()) return;
    if (std::chrono::steady_clock::now() > deadline) break;
  }
  std::ostringstream msg;
  msg << config_.source << ": backend can: " << what << ": no valid answer within " << timeout_s
      << " s from " << missing.size() << " actuator(s):";
  for (size_t j : missing) {
    const Act& a = acts_[j];
    msg << " " << a.who;
    if (a.have) msg << " [state " << static_cast<int>(a.status.state) << ", faults 0x" << std::hex << int(a.status.faults) << std::dec << "]";
    msg << ";";
  }
  if (throw_on_timeout) throw std::runtime_error(msg.str());
  std::fprintf(stderr, "joint_driver (can): %s: %zu actuator(s) did not confirm within %g s (their watchdogs damp)\n",
               what, missing.size(), timeout_s);
}

void CanBackend::Connect() {
  WaitAll("configure (QUERY)", can::ControlOp::kQuery, [](const Act&) { return true; }, true,
          options_.connect_timeout_s);
}

void CanBackend::Enable() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    latched_.store(false);
    fault_code_.store(0);
    fault_text_.store(nullptr);
    for (Act& a : acts_) a.missed = 0;
  }
  WaitAll("activate (CLEAR_FAULTS)", can::ControlOp::kClearFaults,
          [](const Act& a) { return a.status.state != can::ActuatorState::kFault; }, true,
          options_.connect_timeout_s);
  WaitAll("activate (ENABLE)", can::ControlOp::kEnable,
          [](const Act& a) { return a.status.state == can::ActuatorState::kEnabled; }, true,
          options_.connect_timeout_s);
  std::lock_guard<std::mutex> lock(mutex_);
  for (Act& a : acts_) a.fresh = true;  // the ENABLE replies are the first set (master: first Read)
  fresh_count_ = static_cast<int>(acts_.size());
  if (!options_.master) {
    for (Act& a : acts_) a.fresh = false;
    fresh_count_ = 0;
  }
  set_first_ns_ = 0;
  damping_out_.store(false);
  enabled_.store(true);
  cycling_.store(true);
}

void CanBackend::Disable() {
  if (!enabled_.load()) return;
  damping_out_.store(true);
  if (options_.master) {
    for (int i = 0; i < options_.deactivate_damping_cycles; ++i) {
      SendDampingAll();
      std::this_thread::sleep_for(std::chrono::duration<double>(1.0 / options_.cycle_hz));
    }
  } else {  // the receive thread answers every set with damping; wait for a few sets (or 0.5 s)
    const std::uint64_t start = closed_.load();
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
    while (closed_.load() < start + static_cast<std::uint64_t>(options_.deactivate_damping_cycles) &&
           std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  cycling_.store(false);
  enabled_.store(false);
  WaitAll("deactivate (DISABLE)", can::ControlOp::kDisable,
          [](const Act& a) { return a.status.state != can::ActuatorState::kEnabled; }, false,
          std::min(0.5, options_.connect_timeout_s));  // best effort: their watchdogs damp anyway
}

void CanBackend::RxLoop() {
  std::vector<pollfd> fds;
  for (const auto& b : buses_) fds.push_back({b->Fd(), POLLIN, 0});
  const auto timeout_ns = static_cast<std::uint64_t>(options_.status_timeout_s * 1e9);
  while (running_.load(std::memory_order_relaxed)) {
    int wait_ms = 20;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!options_.master && cycling_.load() && fresh_count_ > 0) {
        const std::uint64_t now = NowNs(), due = set_first_ns_ + timeout_ns;
        wait_ms = now >= due ? 0 : static_cast<int>((due - now) / 1000000ull) + 1;
      }
    }
    for (auto& p : fds) p.revents = 0;
    poll(fds.data(), fds.size(), wait_ms);
    bool close = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (size_t b = 0; b < buses_.size(); ++b) {
        can_frame f;
        while (buses_[b]->Receive(f, 0) == can::BusResult::kOk) OnFrame(static_cast<int>(b), f);
      }
      if (!options_.master && cycling_.load() && fresh_count_ > 0 &&
          (fresh_count_ == static_cast<int>(acts_.size()) || NowNs() >= set_first_ns_ + timeout_ns)) {
        CloseCycleLocked();
        scratch_.stamp_ns = measurement_.stamp_ns;
        scratch_.seq = measurement_.seq;
        scratch_.q = measurement_.q;
        scratch_.qd = measurement_.qd;
        scratch_.tau = measurement_.tau;
        scratch_.imu_valid = measurement_.imu_valid;
        std::copy(measurement_.imu_orientation, measurement_.imu_orientation + 4, scratch_.imu_orientation);
        std::copy(measurement_.imu_angular_velocity, measurement_.imu_angular_velocity + 3, scratch_.imu_angular_velocity);
        std::copy(measurement_.imu_linear_acceleration, measurement_.imu_linear_acceleration + 3, scratch_.imu_linear_acceleration);
        close = true;
      }
    }
    if (!close) continue;
    // The driver's law runs here (event driven), outside the lock; scratch_ is written by this thread only.
    wrote_.store(false);
    Listener listener;
    void* context;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      listener = listener_;
      context = listener_context_;
    }
    if (listener) listener(context, scratch_);
    if (!wrote_.load() && enabled_.load()) SendDampingAll();  // the driver did not answer (inactive): damping
  }
}

CanBackendStats CanBackend::Stats() const {
  CanBackendStats s;
  s.cycles = closed_.load();
  s.missing = missing_.load();
  s.bad_frames = bad_frames_.load();
  s.rejected = rejected_.load();
  s.error_frames = error_frames_.load();
  return s;
}

std::vector<double> CanBackend::CycleTimesUs(size_t max) const {
  const std::uint64_t count = cycle_us_count_.load();
  const size_t n = static_cast<size_t>(std::min<std::uint64_t>({count, max, cycle_us_.size()}));
  std::vector<double> out;
  for (std::uint64_t k = count - n; k < count; ++k) out.push_back(cycle_us_[k % cycle_us_.size()]);
  return out;
}

}  // namespace alma::joint_driver
