#include "alma/emulator/emulator.hpp"

#include "alma/joint_driver/joint_law.hpp"

#include <poll.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace alma::emulator {

namespace {
std::uint64_t WallNs() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}
}  // namespace

void Actuator::OnControl(can::ControlOp op) {
  switch (op) {
    case can::ControlOp::kEnable:
      if (state == can::ActuatorState::kDisabled) {
        state = can::ActuatorState::kEnabled;
        command = {};  // free until the first COMMAND
        command_ns = 0;
      }
      break;
    case can::ControlOp::kDisable:
      if (state == can::ActuatorState::kEnabled) state = can::ActuatorState::kDisabled;
      break;
    case can::ControlOp::kSetZero:
      if (state == can::ActuatorState::kDisabled) zero_offset += q;  // q is reported relative to the offset
      break;
    case can::ControlOp::kClearFaults:
      faults &= static_cast<std::uint8_t>(~can::kFaultBadFrame);
      if (state == can::ActuatorState::kFault && (injected & can::kLatchingFaults) == 0) {
        faults &= static_cast<std::uint8_t>(~can::kLatchingFaults);
        state = can::ActuatorState::kDisabled;
      }
      break;
    case can::ControlOp::kQuery:
      break;
  }
}

void Actuator::OnCommand(const can::ImpedanceCommand& c, std::uint64_t now_ns) {
  if (state != can::ActuatorState::kEnabled) return;  // ignored unless enabled
  command = c;
  command_ns = now_ns;
  faults &= static_cast<std::uint8_t>(~can::kFaultCommandTimeout);
}

double Actuator::Torque(std::uint64_t now_ns) {
  if (injected & can::kLatchingFaults) {
    faults |= injected;
    state = can::ActuatorState::kFault;
  }
  const double tmax = config.scaling.tau_max;
  double u = 0.0;
  const double h = stable_pd_period_s;
  const double damping = joint_driver::StablePdFactor(0.0, config.damping_kd, h, stable_pd_inertia) * config.damping_kd;
  if (state == can::ActuatorState::kFault) {
    u = -damping * qd;
  } else if (state == can::ActuatorState::kEnabled) {
    const bool timed_out = command_ns != 0 && now_ns > command_ns + static_cast<std::uint64_t>(config.watchdog_ms * 1e6);
    if (timed_out) {
      faults |= can::kFaultCommandTimeout;
      u = -damping * qd;
    } else if (h > 0.0) {  // position error at the end of the period, PD taken implicitly
      u = command.tau + joint_driver::StablePdFactor(command.kp, command.kd, h, stable_pd_inertia) *
                            (command.kp * (command.q - q - h * qd) + command.kd * (command.qd - qd));
    } else {
      u = command.tau + command.kp * (command.q - q) + command.kd * (command.qd - qd);
    }
  }
  tau = std::clamp(u, -tmax, tmax);
  return tau;
}

can::Status Actuator::MakeStatus() const {
  can::Status s;
  s.q = q - zero_offset;
  s.qd = qd;
  s.tau = tau;
  s.temperature_c = config.temperature_c;
  s.faults = faults;
  s.state = state;
  return s;
}

Emulator::Emulator(const can::CanConfig& config, const EmulatorOptions& options) : config_(config), options_(options) {
  for (size_t b = 0; b < config_.buses.size(); ++b) {
    buses_.push_back(can::OpenBus(config_.buses[b].interface, options_.user_prefix));
    by_node_.emplace_back(static_cast<size_t>(can::kMaxNodeId + 1), -1);
    for (const auto& a : config_.buses[b].actuators) {
      Node n;
      n.bus = static_cast<int>(b);
      n.actuator.config = a;
      by_node_[b][static_cast<size_t>(a.node)] = static_cast<int>(actuators_.size());
      actuators_.push_back(n);
    }
  }
  torque_out_.assign(actuators_.size(), 0.0);
}

Emulator::~Emulator() { Stop(); }

void Emulator::Start() {
  if (running_.exchange(true)) return;
  rx_thread_ = std::thread([this] { RxLoop(); });
  if (!options_.external) dyn_thread_ = std::thread([this] { DynamicsLoop(); });
}

void Emulator::Stop() {
  if (!running_.exchange(false)) return;
  if (rx_thread_.joinable()) rx_thread_.join();
  if (dyn_thread_.joinable()) dyn_thread_.join();
}

int Emulator::IndexOf(const std::string& joint) const {
  for (size_t i = 0; i < actuators_.size(); ++i)
    if (actuators_[i].actuator.config.joint == joint) return static_cast<int>(i);
  return -1;
}

void Emulator::SetTorqueCallback(TorqueCallback cb) {
  std::lock_guard<std::mutex> lock(mutex_);
  torque_cb_ = std::move(cb);
}

void Emulator::SetStablePd(int i, double period_s, double inertia) {
  if (!(period_s >= 0.0) || !(inertia > 0.0))
    throw std::invalid_argument("emulator: stable PD needs period >= 0 and inertia > 0 (actuator " + std::to_string(i) + ")");
  std::lock_guard<std::mutex> lock(mutex_);
  Actuator& a = actuators_.at(static_cast<size_t>(i)).actuator;
  a.stable_pd_period_s = period_s;
  a.stable_pd_inertia = inertia;
}

void Emulator::SetSilent(int i, bool silent) {
  std::lock_guard<std::mutex> lock(mutex_);
  actuators_.at(static_cast<size_t>(i)).silent = silent;
}
void Emulator::SetDropStatusEvery(int n) {
  std::lock_guard<std::mutex> lock(mutex_);
  drop_every_ = n;
}
void Emulator::SetMalformedStatusEvery(int n) {
  std::lock_guard<std::mutex> lock(mutex_);
  malformed_every_ = n;
}
void Emulator::SetCorruptEvery(int n) {
  for (auto& b : buses_) can::SetUserBusCorruptEvery(*b, n);
}
void Emulator::InjectFault(int i, std::uint8_t latching) {
  std::lock_guard<std::mutex> lock(mutex_);
  actuators_.at(static_cast<size_t>(i)).actuator.injected = latching & can::kLatchingFaults;
}
Actuator Emulator::Get(int i) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return actuators_.at(static_cast<size_t>(i)).actuator;
}

void Emulator::SendStatus(size_t i) {
  Node& n = actuators_[i];
  if (n.silent) return;
  ++status_count_;
  if (drop_every_ > 0 && status_count_ % static_cast<std::uint64_t>(drop_every_) == 0) return;
  can_frame f;
  if (can::EncodeStatus(n.actuator.config.node, n.actuator.config.scaling, n.actuator.MakeStatus(), f) != can::CodecStatus::kOk)
    return;
  if (malformed_every_ > 0 && status_count_ % static_cast<std::uint64_t>(malformed_every_) == 0) f.can_dlc = 3;
  buses_[static_cast<size_t>(n.bus)]->Send(f);
}

void Emulator::SetStates(std::uint64_t step, std::uint64_t now_ns, const double* q, const double* qd, const double* tau_meas) {
  bool answer_now = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    step_ = step;
    step_ns_ = now_ns;
    step_opened_wall_ns_ = WallNs();
    step_open_ = true;
    for (size_t i = 0; i < actuators_.size(); ++i) {
      Actuator& a = actuators_[i].actuator;
      a.q = q[i] + a.zero_offset;
      a.qd = qd[i];
      a.tau = tau_meas ? tau_meas[i] : a.tau;
      actuators_[i].commanded = false;
      if (a.injected & can::kLatchingFaults) {
        a.faults |= a.injected;
        a.state = can::ActuatorState::kFault;
      }
    }
    for (size_t i = 0; i < actuators_.size(); ++i) SendStatus(i);
    // Nobody enabled but the driver did take over once (e.g. it disabled everything): answer at once.
    answer_now = ever_enabled_.load();
    for (const Node& n : actuators_)
      if (n.actuator.state == can::ActuatorState::kEnabled && !n.silent) answer_now = false;
  }
  if (answer_now) {
    std::unique_lock<std::mutex> lock(mutex_);
    MaybeAnswerLocked(true);
  }
}

// External mode: once every enabled, answering actuator has its COMMAND for the open step (or on timeout), the
// torques of that step go to the callback. Called with mutex_ held; releases it around the callback.
void Emulator::MaybeAnswerLocked(bool timeout) {
  if (!step_open_ || !ever_enabled_.load()) return;  // before the driver took over, the simulator waits
  if (!timeout) {
    for (const Node& n : actuators_)
      if (n.actuator.state == can::ActuatorState::kEnabled && !n.silent && !n.commanded) return;
  }
  for (size_t i = 0; i < actuators_.size(); ++i)
    torque_out_[i] = actuators_[i].silent ? 0.0 : actuators_[i].actuator.Torque(step_ns_);
  step_open_ = false;
  const TorqueCallback* cb = &torque_cb_;  // set before Start(), not changed while running (no copy per step)
  const std::uint64_t step = step_;
  mutex_.unlock();
  if (*cb) (*cb)(step, torque_out_.data(), static_cast<int>(torque_out_.size()));
  mutex_.lock();
}

void Emulator::HandleFrame(int bus, const can_frame& f, std::uint64_t now_ns) {
  int node = 0;
  const can::FrameKind kind = can::Classify(f, &node);
  if (kind != can::FrameKind::kCommand && kind != can::FrameKind::kControl) return;  // STATUS of others, errors
  const int index = by_node_[static_cast<size_t>(bus)][static_cast<size_t>(node)];
  if (index < 0) return;  // another node
  Node& n = actuators_[static_cast<size_t>(index)];
  if (n.silent) return;
  Actuator& a = n.actuator;
  if (kind == can::FrameKind::kControl) {
    can::ControlOp op;
    if (can::DecodeControl(f, node, op) != can::CodecStatus::kOk) {
      a.faults |= can::kFaultBadFrame;
      bad_frames_.fetch_add(1);
    } else {
      a.OnControl(op);
      if (op == can::ControlOp::kEnable && a.state == can::ActuatorState::kEnabled) {
        ever_enabled_.store(true);
        a.command_ns = options_.external ? step_ns_ : now_ns;
      }
    }
    SendStatus(static_cast<size_t>(index));
    return;
  }
  can::ImpedanceCommand c;
  if (can::DecodeCommand(f, a.config.scaling, node, c) != can::CodecStatus::kOk) {
    a.faults |= can::kFaultBadFrame;
    bad_frames_.fetch_add(1);
    if (!options_.external) SendStatus(static_cast<size_t>(index));
    return;
  }
  commands_.fetch_add(1, std::memory_order_relaxed);
  a.OnCommand(c, options_.external ? step_ns_ : now_ns);
  if (options_.external) {
    n.commanded = true;
    MaybeAnswerLocked(false);
  } else {
    SendStatus(static_cast<size_t>(index));  // the reply: state sampled after the command was applied
  }
}

void Emulator::RxLoop() {
  std::vector<pollfd> fds;
  for (const auto& b : buses_) fds.push_back({b->Fd(), POLLIN, 0});
  const auto timeout_ns = static_cast<std::uint64_t>(options_.command_timeout_s * 1e9);
  while (running_.load()) {
    for (auto& p : fds) p.revents = 0;
    poll(fds.data(), fds.size(), 5);
    for (size_t b = 0; b < buses_.size(); ++b) {
      can_frame f;
      while (buses_[b]->Receive(f, 0) == can::BusResult::kOk) {
        std::unique_lock<std::mutex> lock(mutex_);
        HandleFrame(static_cast<int>(b), f, WallNs());
      }
    }
    if (options_.external) {
      std::unique_lock<std::mutex> lock(mutex_);
      if (step_open_ && ever_enabled_.load() && WallNs() > step_opened_wall_ns_ + timeout_ns) MaybeAnswerLocked(true);
    }
  }
}

void Emulator::DynamicsLoop() {
  const double dt = 1.0 / config_.cycle_hz;
  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(dt * 1e9));
  auto next = std::chrono::steady_clock::now();
  while (running_.load()) {
    next += period;
    std::this_thread::sleep_until(next);
    const auto now = std::chrono::steady_clock::now();
    if (now - next > 50 * period) next = now;  // far behind (machine busy): no burst
    std::lock_guard<std::mutex> lock(mutex_);
    const std::uint64_t now_ns = WallNs();
    for (Node& n : actuators_) {
      Actuator& a = n.actuator;
      const double u = n.silent ? 0.0 : a.Torque(now_ns);
      const double qdd = (u - a.config.damping * a.qd) / a.config.inertia;
      a.qd += qdd * dt;  // semi-implicit Euler
      a.q += a.qd * dt;
    }
  }
}

}  // namespace alma::emulator
