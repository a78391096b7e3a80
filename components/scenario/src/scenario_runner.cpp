// `alma scenario run`: the scenario's stack composed in this process, lockstep against Bullet, monitored and scored.
#include "alma/scenario/scenario_runner.hpp"

#include "alma/model/algorithms.hpp"
#include "alma/model/data.hpp"
#include "alma/model/model.hpp"
#include "alma/planner/object_models.hpp"
#include "alma/recorder/dds.hpp"
#include "alma/runtime/host.hpp"
#include "alma/runtime/launch.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/subscription.hpp"
#include "alma/scenario/stack.hpp"

#include <array>
#include <cstring>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <thread>

namespace alma::scenario {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kRecordEverySteps = 10;  // 100 Hz series
constexpr int kNumSlots = 6;  // contact slots of RobotState.contact / contact_force (ContactSlots())
// A slot's Bullet contact force counts as a push on a door while the frame is this close to the panel's surface
// (contact spheres and the elbow's cylinder have radii of 2.5-4.5 cm) and over the panel, within kPanelMargin of it.
constexpr double kObjectContactGap = 0.07;
constexpr double kElbowContactGap = 0.12;  // ARM_ELBOW: the upper arm's side touches up to ~10 cm from the frame
constexpr double kPanelMargin = 0.05;
constexpr double kContactForceThreshold = 5.0;  // [N] first_contact_time

int SlotOf(const std::string& frame) {
  const auto& slots = ContactSlots();
  for (int i = 0; i < kNumSlots; ++i)
    if (frame == slots[i]) return i;
  return -1;
}

struct Sample {
  double t = 0;
  Eigen::Vector3d base = Eigen::Vector3d::Zero();
  Eigen::Vector3d base_estimate = Eigen::Vector3d::Constant(kNaN);  // the estimator's RobotState
  double arm_force_estimate = kNaN;  // |estimated force| at the ARM_EE slot (what the object estimate integrates)
  double yaw = 0;
  std::vector<double> truth, estimate;            // per object DoF, planner convention
  std::array<double, kNumSlots> force{};          // contact force norm per slot [N]
  std::array<Eigen::Vector3d, kNumSlots> force_vector;  // the contact force on the robot per slot, in I [N]
  std::array<double, kNumSlots> door_push{};      // its component along the normal of the door it is on [N]
  std::array<bool, kNumSlots> contact{};
  std::array<int, kNumSlots> door{};              // the door (object index) the slot is on, -1: none
  std::array<double, kNumSlots> edge_distance{};  // how far inside that door's panel rectangle the slot is [m]
  std::vector<std::array<double, kNumSlots>> inside;  // per object: how far inside its panel rectangle [m] (doors)
  std::array<double, 4> foot_tangential{};        // |(f_x, f_y)| of each foot's contact force [N]
  Eigen::Vector3d ee = Eigen::Vector3d::Zero();   // ARM_EE position (FK of the true state)
  std::array<double, 6> arm_q{}, arm_tau{};       // the last six joints (the arm): true position, measured torque
  std::array<Eigen::Vector3d, 4> feet;            // foot frame positions (FK of the true state)
};

/// Records the simulator's truth and the estimator's object estimate (callbacks on the DDS/sim thread).
class Monitor {
 public:
  Monitor(runtime::Participant& p, const planner::PlannerConfig& config, const model::Model& model)
      : config_(config), model_(model), data_(model) {
    for (const auto& o : config.objects)
      for (int i = 0; i < o.Dofs(); ++i) coordinates_.push_back({o.kind, i});
    for (const auto& f : config.foot_frames) foot_frames_.push_back(model.FrameIndex(f));
    ee_frame_ = model.FrameIndex("ARM_EE");
    for (int k = 0; k < kNumSlots; ++k)
      slot_frames_[k] = model.HasFrame(ContactSlots()[k]) ? model.FrameIndex(ContactSlots()[k]) : -1;
    for (const auto& o : config.objects)
      doors_.push_back(o.kind == planner::ObjectKind::kDoor ? planner::MakeDoor(o.door) : nullptr);
    estimate_.assign(coordinates_.size(), kNaN);
    truth_.assign(coordinates_.size(), kNaN);
    balls_.assign(config.objects.size(), BallTrack{});  // before the truth subscription (TrackBalls)
    objects_sub_ = std::make_unique<runtime::Subscription<msg::ObjectState>>(
        p, "/alma/sim/truth/objects", runtime::QosProfile::kState, [this](const msg::ObjectState& m) { OnTruthObjects(m); });
    estimate_sub_ = std::make_unique<runtime::Subscription<msg::ObjectState>>(
        p, "/alma/object_state", runtime::QosProfile::kState, [this](const msg::ObjectState& m) { OnEstimate(m); });
    robot_sub_ = std::make_unique<runtime::Subscription<msg::RobotState>>(
        p, "/alma/sim/truth/robot", runtime::QosProfile::kState, [this](const msg::RobotState& m) { OnTruthRobot(m); });
    clock_sub_ = std::make_unique<runtime::Subscription<msg::SimClock>>(p, "/alma/sim/clock", runtime::QosProfile::kStatus);
    state_sub_ = std::make_unique<runtime::Subscription<msg::RobotState>>(
        p, "/alma/robot_state", runtime::QosProfile::kState, [this](const msg::RobotState& m) {
          std::lock_guard<std::mutex> lock(mutex_);
          for (int i = 0; i < 3; ++i) base_estimate_[i] = m.valid() ? m.base_position()[i] : kNaN;
          const auto& f = m.contact_force();
          arm_force_estimate_ = Eigen::Vector3d(f[3 * 4], f[3 * 4 + 1], f[3 * 4 + 2]).norm();
        });
    plan_sub_ = std::make_unique<runtime::Subscription<msg::MpcPlan>>(
        p, "/alma/mpc_plan", runtime::QosProfile::kPlan, [this](const msg::MpcPlan& m) { OnPlan(m); });
    grasp_sub_ = std::make_unique<runtime::Subscription<msg::Grasp>>(
        p, "/alma/sim/truth/grasp", runtime::QosProfile::kStatus, [this](const msg::Grasp& m) { OnGrasp(m); });
  }
  ~Monitor() {
    grasp_sub_.reset();
    plan_sub_.reset();
    state_sub_.reset();
    clock_sub_.reset();
    robot_sub_.reset();
    estimate_sub_.reset();
    objects_sub_.reset();
  }
  double SimTime() const {
    msg::SimClock c;
    return clock_sub_->Latest(c) ? c.sim_time_ns() * 1e-9 : 0.0;
  }
  std::vector<Sample> Samples() {
    std::lock_guard<std::mutex> lock(mutex_);
    return samples_;
  }
  /// Per scenario object: the simulator's release of a held ball and the ball's first touchdown after it.
  struct BallTrack {
    bool held = false;               // held at start (the simulator's grasp truth)
    double release_t = kNaN;         // simulator time of the release [s]
    bool landed = false;
    Eigen::Vector2d landing = Eigen::Vector2d::Constant(kNaN);  // where the centre crossed z = radius (x, y)
    double landing_t = kNaN;
    double prev_z = kNaN;
    Eigen::Vector2d prev_xy = Eigen::Vector2d::Zero();
  };
  std::vector<BallTrack> Balls() {
    std::lock_guard<std::mutex> lock(mutex_);
    return balls_;
  }
  /// One line per received plan: t0, solver status, iterations, cost, solve time, largest |x| and |u|, planned base
  /// position at the first and the last node.
  std::vector<std::array<double, 17>> Plans() {
    std::lock_guard<std::mutex> lock(mutex_);
    return plans_;
  }

 private:
  void Fill(const msg::ObjectState& m, std::vector<double>& out, bool sim_convention) {
    size_t c = 0;
    for (size_t j = 0; j < config_.objects.size(); ++j) {
      const int dofs = config_.objects[j].Dofs();
      for (uint32_t e = 0; e < std::min<uint32_t>(m.count(), msg::MAX_OBJECTS); ++e) {
        const auto& entry = m.objects()[e];
        // By name (the simulator groups its objects by kind: its ids are not the scenario's order), else by id.
        const std::size_t len = strnlen(entry.name().data(), entry.name().size());
        if (len > 0 ? config_.objects[j].id.compare(0, std::string::npos, entry.name().data(), len) != 0 : entry.id() != j)
          continue;
        for (int i = 0; i < dofs && i < static_cast<int>(entry.nq()); ++i)
          out[c + i] = sim_convention ? PlannerCoordinate(config_.objects[j].kind, i, entry.q()[i]) : entry.q()[i];
      }
      c += dofs;
    }
  }
  void OnPlan(const msg::MpcPlan& m) {
    double xmax = 0, umax = 0;
    size_t xarg = 0, uarg = 0;  // where the largest entries are: (node, index) as node * n + index
    for (size_t i = 0; i < m.x().size(); ++i)
      if (std::abs(m.x()[i]) > xmax) xmax = std::abs(m.x()[i]), xarg = i;
    for (size_t i = 0; i < m.u().size(); ++i)
      if (std::abs(m.u()[i]) > umax) umax = std::abs(m.u()[i]), uarg = i;
    const double nxd = std::max<double>(1, m.nx()), nud = std::max<double>(1, m.nu());
    std::lock_guard<std::mutex> lock(mutex_);
    // Planned base position (x = (h_com 6, q_b = (r, euler) 6, ...), thesis (2.2)) at the first and last node.
    const size_t nx = m.nx(), last = m.nodes() > 0 ? (m.nodes() - 1) * nx : 0;
    auto at = [&](size_t i) { return i < m.x().size() ? m.x()[i] : kNaN; };
    plans_.push_back({m.t0_ns() * 1e-9, static_cast<double>(m.solver_status()), static_cast<double>(m.iterations()),
                      m.cost(), m.solve_time_ms(), xmax, umax, at(6), at(7), at(8), at(last + 6), at(last + 7),
                      at(last + 8), std::floor(xarg / nxd), static_cast<double>(xarg % static_cast<size_t>(nxd)),
                      std::floor(uarg / nud), static_cast<double>(uarg % static_cast<size_t>(nud))});
  }
  void OnTruthObjects(const msg::ObjectState& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    Fill(m, truth_, true);
    TrackBalls(m.header().stamp_ns() * 1e-9);
  }
  void OnGrasp(const msg::Grasp& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::size_t len = strnlen(m.name().data(), m.name().size());
    for (size_t j = 0; j < config_.objects.size(); ++j) {
      if (config_.objects[j].id.compare(0, std::string::npos, m.name().data(), len) != 0) continue;
      if (m.state() == msg::GRASP_HELD) balls_[j].held = true;
      if (m.state() == msg::GRASP_RELEASED && !std::isfinite(balls_[j].release_t))
        balls_[j].release_t = m.header().stamp_ns() * 1e-9;
    }
  }
  /// The first touchdown of each ball after its release, from the truth at every simulator step: its centre
  /// crossing z = radius + 2 mm downwards, interpolated between the two steps (thesis 3.4.2: where it lands).
  void TrackBalls(double t) {
    size_t off = 0;
    for (size_t j = 0; j < config_.objects.size(); off += config_.objects[j].Dofs(), ++j) {
      const auto& o = config_.objects[j];
      if (o.kind != planner::ObjectKind::kBall) continue;
      BallTrack& b = balls_[j];
      const double z = truth_[off + 2];
      const Eigen::Vector2d xy(truth_[off], truth_[off + 1]);
      const double level = o.ball.radius + 0.002;
      const bool free = !o.attached_to.empty() ? std::isfinite(b.release_t) && t > b.release_t : true;
      if (free && !b.landed && std::isfinite(b.prev_z) && b.prev_z > level && z <= level) {
        const double a = (b.prev_z - level) / (b.prev_z - z);
        b.landing = (1 - a) * b.prev_xy + a * xy;
        b.landing_t = t - (1 - a) * 1e-3;
        b.landed = true;
      }
      b.prev_z = z;
      b.prev_xy = xy;
    }
  }
  void OnEstimate(const msg::ObjectState& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    Fill(m, estimate_, false);
  }
  void OnTruthRobot(const msg::RobotState& m) {
    if (m.header().seq() % kRecordEverySteps != 0) return;
    std::lock_guard<std::mutex> lock(mutex_);
    Sample s;
    s.t = m.header().stamp_ns() * 1e-9;
    for (int i = 0; i < 3; ++i) s.base[i] = m.base_position()[i];
    const auto& o = m.base_orientation();
    const Eigen::Quaterniond quat(o[3], o[0], o[1], o[2]);
    const Eigen::Matrix3d R = quat.normalized().toRotationMatrix();
    s.yaw = std::atan2(R(1, 0), R(0, 0));
    s.truth = truth_;
    s.estimate = estimate_;
    s.base_estimate = base_estimate_;
    s.arm_force_estimate = arm_force_estimate_;
    for (int k = 0; k < kNumSlots; ++k) {
      s.contact[k] = m.contact()[k];
      s.force_vector[k] = Eigen::Vector3d(m.contact_force()[3 * k], m.contact_force()[3 * k + 1], m.contact_force()[3 * k + 2]);
      s.force[k] = s.force_vector[k].norm();
      if (k < 4) s.foot_tangential[k] = std::hypot(m.contact_force()[3 * k], m.contact_force()[3 * k + 1]);
    }
    Eigen::VectorXd q = model_.Neutral();
    q.head<3>() = s.base;
    q.segment<4>(3) = Eigen::Vector4d(o[0], o[1], o[2], o[3]).normalized();
    for (int j = 0; j < model_.nj(); ++j) q[7 + j] = m.q()[j];
    model::ForwardKinematics<double>(model_, data_, q);
    for (size_t f = 0; f < foot_frames_.size() && f < 4; ++f) s.feet[f] = data_.frame_position[foot_frames_[f]];
    s.ee = data_.frame_position[ee_frame_];
    LocateOnDoors(s);
    for (int i = 0; i < 6 && model_.nj() >= 6; ++i) {
      s.arm_q[i] = m.q()[model_.nj() - 6 + i];
      s.arm_tau[i] = m.tau()[model_.nj() - 6 + i];
    }
    samples_.push_back(std::move(s));
  }

  /// For each contact slot: the door whose panel it is on (gap within kObjectContactGap, over the panel), in the
  /// planner's door model (2.13) at the true door angle.
  void LocateOnDoors(Sample& s) {
    s.door.fill(-1);
    s.door_push.fill(0.0);
    s.edge_distance.fill(-std::numeric_limits<double>::infinity());
    s.inside.assign(doors_.size(), s.edge_distance);
    int off = 0;
    for (size_t j = 0; j < doors_.size(); off += config_.objects[j].Dofs(), ++j) {
      if (!doors_[j] || !std::isfinite(s.truth[off])) continue;
      const double q = s.truth[off], v = 0.0;
      const auto& d = config_.objects[j].door;
      for (int k = 0; k < kNumSlots; ++k) {
        if (slot_frames_[k] < 0) continue;
        planner::ContactKinematics c{data_.frame_position[slot_frames_[k]], Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
        doors_[j]->EvaluatePair(&q, &v, c, pair_);
        const Eigen::Vector3d& r = pair_.frame_coordinates;  // x along the panel from the hinge, z up
        const double inside = std::min({r.x(), d.width - r.x(), r.z(), d.height - r.z()});
        s.inside[j][k] = inside;
        const double gate = ContactSlots()[k] == "ARM_ELBOW" ? kElbowContactGap : kObjectContactGap;
        if (pair_.gap > gate || pair_.gap < -d.thickness || inside < -kPanelMargin) continue;
        if (s.door[k] < 0 || inside > s.edge_distance[k]) {
          s.door[k] = static_cast<int>(j);
          s.edge_distance[k] = inside;
          // The panel pushes the robot away from it, along grad phi (2.13): a foot near the panel that stands on
          // the ground has an upward force, not a push.
          s.door_push[k] = std::max(0.0, s.force_vector[k].dot(pair_.dgap_dr.transpose().normalized()));
        }
      }
    }
  }

  const planner::PlannerConfig& config_;
  const model::Model& model_;
  model::Data<double> data_;
  std::vector<std::pair<planner::ObjectKind, int>> coordinates_;
  std::vector<int> foot_frames_;
  int ee_frame_ = 0;
  std::array<int, kNumSlots> slot_frames_{};
  std::vector<std::unique_ptr<planner::ObjectModel>> doors_;  // per object; null for non-doors
  planner::PairQuantities pair_;
  std::mutex mutex_;
  std::vector<double> truth_, estimate_;
  Eigen::Vector3d base_estimate_ = Eigen::Vector3d::Constant(kNaN);
  double arm_force_estimate_ = kNaN;
  std::vector<Sample> samples_;
  std::vector<std::array<double, 17>> plans_;
  std::vector<BallTrack> balls_;
  std::unique_ptr<runtime::Subscription<msg::MpcPlan>> plan_sub_;
  std::unique_ptr<runtime::Subscription<msg::Grasp>> grasp_sub_;
  std::unique_ptr<runtime::Subscription<msg::ObjectState>> objects_sub_, estimate_sub_;
  std::unique_ptr<runtime::Subscription<msg::RobotState>> robot_sub_, state_sub_;
  std::unique_ptr<runtime::Subscription<msg::SimClock>> clock_sub_;
};

int ObjectIndex(const planner::PlannerConfig& c, const std::string& id) {
  for (size_t j = 0; j < c.objects.size(); ++j)
    if (c.objects[j].id == id) return static_cast<int>(j);
  return -1;
}
int ObjectOffset(const planner::PlannerConfig& c, int j) {
  int off = 0;
  for (int i = 0; i < j; ++i) off += c.objects[i].Dofs();
  return off;
}

struct ObjectSummary {
  std::vector<double> final, target;
  double estimate_error_max_rel = kNaN;
};

ObjectSummary Summarize(const planner::PlannerConfig& c, int j, const std::vector<Sample>& samples) {
  ObjectSummary out;
  const auto& o = c.objects[j];
  const int off = ObjectOffset(c, j);
  for (int i = 0; i < o.Dofs(); ++i) {
    out.final.push_back(samples.empty() ? kNaN : samples.back().truth[off + i]);
    out.target.push_back(i < o.target_position.size() ? o.target_position[i] : kNaN);
  }
  // Largest estimate error over the run relative to the largest motion of the object (thesis fig. 3.13).
  // The motion is measured from the first sample that has a truth (the simulator's first truth arrives after the
  // monitor's first sample; measuring from that NaN left the range at its 0.05 floor).
  double err = 0, range = 0;
  bool any = false;
  std::vector<double> start(o.Dofs(), kNaN);
  for (const auto& s : samples) {
    for (int i = 0; i < o.Dofs(); ++i) {
      const double tr = s.truth[off + i], es = s.estimate[off + i];
      if (!std::isfinite(start[i]) && std::isfinite(tr)) start[i] = tr;
      if (std::isfinite(tr) && std::isfinite(start[i])) range = std::max(range, std::abs(tr - start[i]));
      if (std::isfinite(tr) && std::isfinite(es)) {
        err = std::max(err, std::abs(es - tr));
        any = true;
      }
    }
  }
  if (any) out.estimate_error_max_rel = err / std::max(range, 0.05);
  return out;
}

double FootSlipMax(const std::vector<Sample>& samples) {
  double worst = 0;
  for (int f = 0; f < 4; ++f) {
    bool in_contact = false;
    Eigen::Vector2d anchor = Eigen::Vector2d::Zero();
    for (const auto& s : samples) {
      if (!s.contact[f]) {
        in_contact = false;
        continue;
      }
      const Eigen::Vector2d p = s.feet[f].head<2>();
      if (!in_contact) {
        in_contact = true;
        anchor = p;
      }
      worst = std::max(worst, (p - anchor).norm());
    }
  }
  return worst;
}

double Metric(const planner::Criterion& c, const planner::PlannerConfig& config, const std::vector<Sample>& samples,
              const std::vector<Monitor::BallTrack>& balls, bool* measured) {
  *measured = true;
  if (samples.empty()) {
    *measured = false;
    return kNaN;
  }
  const int j = c.object.empty() ? -1 : ObjectIndex(config, c.object);
  if (c.metric == "object_final_error" && j >= 0) {
    const ObjectSummary o = Summarize(config, j, samples);
    double e = 0;
    for (size_t i = 0; i < o.final.size(); ++i) e = std::max(e, std::abs(o.final[i] - o.target[i]));
    return e;
  }
  if (c.metric == "estimate_error_max_rel" && j >= 0) return Summarize(config, j, samples).estimate_error_max_rel;
  if ((c.metric == "landing_error" || c.metric == "release_time") && j >= 0 &&
      config.objects[j].kind == planner::ObjectKind::kBall) {
    // Ball throw (3.4.2) on the simulator's truth: where the ball first touches the ground after the release, its
    // horizontal distance from the target; the simulator's release time. Never released / never landed: infinite.
    const Monitor::BallTrack& b = balls[j];
    if (c.metric == "release_time")
      return std::isfinite(b.release_t) ? b.release_t : std::numeric_limits<double>::infinity();
    if (!b.landed) return std::numeric_limits<double>::infinity();
    return (b.landing - config.objects[j].target_position.head<2>()).norm();
  }
  if (c.metric == "peak_normal_force") {
    double peak = 0;
    std::vector<int> slots;
    if (!c.contact.empty()) slots.push_back(SlotOf(c.contact));
    else
      for (const auto& f : config.manipulation_frames) slots.push_back(SlotOf(f));
    for (const auto& s : samples)
      for (int k : slots)
        if (k >= 0) peak = std::max(peak, s.force[k]);
    return peak;
  }
  const bool contact_metric = c.metric == "contact_impulse_share" || c.metric == "contact_impulse" ||
                              c.metric == "first_contact_time" || c.metric == "first_contact_edge_distance";
  if (contact_metric || c.metric == "initial_edge_distance") {
    // Pushes on doors: a slot's Bullet force while it is on a door's panel (LocateOnDoors), within the window.
    const int k = SlotOf(c.contact);
    if (k < 0) {
      *measured = false;
      return kNaN;
    }
    auto on = [&](const Sample& s, int slot) { return s.door[slot] >= 0 && (j < 0 || s.door[slot] == j); };
    if (c.metric == "initial_edge_distance") {  // how far inside the object's panel the frame starts (< 0: off it)
      for (const auto& first : samples)  // the first sample with the door's truth
        if (j >= 0 && j < static_cast<int>(first.inside.size()) && std::isfinite(first.inside[j][k]))
          return first.inside[j][k];
      *measured = false;
      return kNaN;
    }
    double mine = 0, all = 0, prev_t = samples.front().t;
    for (const auto& s : samples) {
      const double dt = s.t - prev_t;
      prev_t = s.t;
      if (s.t < c.window_start || s.t > c.window_end) continue;
      if (on(s, k) && s.door_push[k] > kContactForceThreshold) {
        if (c.metric == "first_contact_time") return s.t;
        if (c.metric == "first_contact_edge_distance") return s.edge_distance[k];
      }
      for (int slot = 0; slot < kNumSlots; ++slot) {
        if (!on(s, slot)) continue;
        all += s.door_push[slot] * dt;
        if (slot == k) mine += s.door_push[slot] * dt;
      }
    }
    if (c.metric == "contact_impulse") return mine;
    if (c.metric == "contact_impulse_share") return all > 0 ? mine / all : 0.0;
    return c.metric == "first_contact_time" ? std::numeric_limits<double>::infinity()  // never touched
                                            : -std::numeric_limits<double>::infinity();
  }
  if (c.metric == "base_height_min") {
    double lo = std::numeric_limits<double>::infinity();
    for (const auto& s : samples) lo = std::min(lo, s.base.z());
    return lo;
  }
  if (c.metric == "base_position_error_max") {  // from the base reference the planner is asked to hold
    const Eigen::Vector3d ref = config.base_target_position;
    double e = 0;
    for (const auto& s : samples) e = std::max(e, (s.base - ref).norm());
    return e;
  }
  if (c.metric == "goal_distance") return (samples.back().base.head<2>() - config.base_target_position.head<2>()).norm();
  if (c.metric == "foot_slip_max") return FootSlipMax(samples);
  *measured = false;  // a planner-model metric (penetration, pulling, ...) that Bullet does not measure
  return kNaN;
}

void WriteSeries(const std::string& path, const planner::PlannerConfig& config, const std::vector<Sample>& samples) {
  std::ofstream out(path);
  out << "t,base_x,base_y,base_z,base_yaw,base_x_est,base_y_est,base_z_est";
  for (const auto& o : config.objects)
    for (int i = 0; i < o.Dofs(); ++i) out << "," << o.id << "_q" << i << "_true," << o.id << "_q" << i << "_est";
  const auto& slots = ContactSlots();
  for (int k = 0; k < kNumSlots; ++k) out << "," << slots[k] << "_force";
  for (int f = 0; f < 4; ++f) out << "," << slots[f] << "_x," << slots[f] << "_y," << slots[f] << "_contact," << slots[f] << "_tangential";
  out << ",ee_x,ee_y,ee_z,ARM_EE_force_est";
  for (int i = 0; i < 6; ++i) out << ",arm_q" << i;
  for (int i = 0; i < 6; ++i) out << ",arm_tau" << i;
  for (int k = 0; k < kNumSlots; ++k) out << "," << slots[k] << "_on_door";  // object index, -1: none
  out << "\n";
  for (const auto& s : samples) {
    out << s.t << "," << s.base.x() << "," << s.base.y() << "," << s.base.z() << "," << s.yaw << ","
        << s.base_estimate.x() << "," << s.base_estimate.y() << "," << s.base_estimate.z();
    for (size_t i = 0; i < s.truth.size(); ++i) out << "," << s.truth[i] << "," << s.estimate[i];
    for (int k = 0; k < kNumSlots; ++k) out << "," << s.force[k];
    for (int f = 0; f < 4; ++f) out << "," << s.feet[f].x() << "," << s.feet[f].y() << "," << (s.contact[f] ? 1 : 0) << "," << s.foot_tangential[f];
    out << "," << s.ee.x() << "," << s.ee.y() << "," << s.ee.z() << "," << s.arm_force_estimate;
    for (double v : s.arm_q) out << "," << v;
    for (double v : s.arm_tau) out << "," << v;
    for (int k = 0; k < kNumSlots; ++k) out << "," << s.door[k];
    out << "\n";
  }
}

nlohmann::json Number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace

void CheckScenario(const std::string& name_or_file, const std::vector<std::string>& overrides) {
  const planner::Scenario s = LoadFullStackScenario(name_or_file, overrides, nullptr);
  const StackSettings settings = ReadStackSettings(s);
  const model::Model model = model::Model::FromUrdfFile(s.planner.urdf_path, model::ModelOptions::AlmaC());
  (void)MakeWorld(s, ResolvedConfig(s, model), settings);
}

RunOutcome RunScenario(const std::string& name_or_file, const RunOptions& options) {
  const auto wall_start = std::chrono::steady_clock::now();
  std::vector<std::string> overrides;  // run.sim.set, then the command line's
  const planner::Scenario s = LoadFullStackScenario(name_or_file, options.overrides, &overrides);
  const StackSettings settings = ReadStackSettings(s);
  const model::Model model = model::Model::FromUrdfFile(s.planner.urdf_path, model::ModelOptions::AlmaC());
  const planner::PlannerConfig config = ResolvedConfig(s, model);

  fs::create_directories(options.out_dir);
  const std::string dir = fs::absolute(options.out_dir).string();
  const std::string world_file = dir + "/world.yaml";
  const std::string launch_file = dir + "/launch.yaml";
  {
    std::ofstream w(world_file);
    w << "# Generated by alma scenario run from " << s.file << " (docs/scenarios.md)\n" << MakeWorld(s, config, settings) << "\n";
    std::ofstream l(launch_file);
    l << "# Generated by alma scenario run from " << s.file << ": alma launch " << launch_file << " --composed\n"
      << MakeLaunch(s, overrides, world_file, settings) << "\n";
    if (!w || !l) throw std::runtime_error("cannot write into the output directory '" + dir + "'");
  }
  const runtime::LaunchFile launch = runtime::LoadLaunchFile(launch_file);  // validates every parameter

  RunOutcome outcome;
  std::vector<Sample> samples;
  std::vector<std::array<double, 17>> plans;
  std::vector<Monitor::BallTrack> balls;
  bool failed = false, timed_out = false;
  {
    runtime::Participant participant("alma_scenario", launch.transport);
    runtime::ComponentHost::Options host_options;
    host_options.lockstep_names = {"control"};
    runtime::ComponentHost host(participant, runtime::ComponentRegistry::Global(), host_options);
    for (const auto& p : launch.processes)
      for (const auto& spec : p.components) host.Add(spec);
    Monitor monitor(participant, config, model);
    std::unique_ptr<recorder::Recorder> bag;
    if (options.record_bag) {  // every topic of the run (alma bag info / play / echo DIR/run.mcap)
      recorder::RecorderOptions ro;
      ro.path = dir + "/run.mcap";
      ro.all = true;
      ro.participant_name = "alma_scenario_bag";
      bag = std::make_unique<recorder::Recorder>(ro);
      // The recorder's readers must match the stack's writers before the first step, or the start is lost.
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
    }
    host.Start();
    const double end = s.run.duration - 0.0015;
    double last_report = -1.0;
    while (true) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      const double t = monitor.SimTime();
      if (!options.quiet && t - last_report >= 1.0) {
        std::fprintf(stderr, "alma scenario: %s t = %.1f / %.1f s\n", s.name.c_str(), t, s.run.duration);
        last_report = t;
      }
      if (t >= end) break;
      if (host.AnyFailed()) {
        failed = true;
        break;
      }
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count() > options.wall_timeout_s) {
        timed_out = true;
        break;
      }
    }
    outcome.sim_time_s = monitor.SimTime();
    host.RequestStop();
    host.Join();
    samples = monitor.Samples();
    plans = monitor.Plans();
    balls = monitor.Balls();
    if (bag) {
      bag->Stop();
      outcome.bag_messages = bag->Written();
      outcome.bag_error = bag->Error();
    }
  }
  outcome.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  nlohmann::json m;
  m["scenario"] = s.name;
  m["file"] = s.file;
  m["overrides"] = options.overrides;
  m["sim_time_s"] = outcome.sim_time_s;
  if (options.record_bag) m["bag"] = {{"file", "run.mcap"}, {"messages", outcome.bag_messages}, {"error", outcome.bag_error}};
  m["wall_time_s"] = outcome.wall_time_s;
  m["stack"] = {{"mode", settings.lockstep ? "lockstep" : "realtime"},
                {"estimator", settings.ground_truth_estimator ? "ground_truth" : "open_loop"},
                {"wbc_mode", settings.wbc_mode}};
  bool success = !failed && !timed_out;
  nlohmann::json criteria = nlohmann::json::array();
  for (const auto& c : settings.criteria) {
    bool measured = false;
    const double v = Metric(c, config, samples, balls, &measured);
    // A non-finite value (first_contact_time of a frame that never pushed: infinite) never passes.
    const bool pass = measured && std::isfinite(v) && (c.at_least ? v >= c.threshold : v <= c.threshold);
    if (measured) success = success && pass;
    criteria.push_back({{"name", c.name}, {"metric", c.metric}, {"value", Number(v)}, {"threshold", c.threshold},
                        {"at_least", c.at_least}, {"measured", measured}, {"pass", pass}});
  }
  if (failed) criteria.push_back({{"name", "components_ran"}, {"value", 0}, {"threshold", 1}, {"pass", false}});
  if (timed_out) criteria.push_back({{"name", "finished_in_time"}, {"value", 0}, {"threshold", 1}, {"pass", false}});
  m["criteria"] = criteria;
  nlohmann::json objects = nlohmann::json::array();
  for (size_t j = 0; j < config.objects.size(); ++j) {
    const ObjectSummary o = Summarize(config, static_cast<int>(j), samples);
    nlohmann::json fin = nlohmann::json::array(), tgt = nlohmann::json::array();
    for (double v : o.final) fin.push_back(Number(v));
    for (double v : o.target) tgt.push_back(Number(v));
    nlohmann::json entry = {{"id", config.objects[j].id}, {"final", fin}, {"target", tgt},
                            {"estimate_error_max_rel", Number(o.estimate_error_max_rel)}};
    if (config.objects[j].kind == planner::ObjectKind::kBall) {  // the throw on the simulator's truth
      const auto& b = balls[j];
      entry["held_at_start"] = b.held;
      entry["release_time"] = Number(b.release_t);
      entry["landing_time"] = Number(b.landing_t);
      entry["landing_point"] = {Number(b.landing.x()), Number(b.landing.y())};
    }
    objects.push_back(entry);
  }
  m["objects"] = objects;
  m["success"] = success;
  outcome.success = success;
  outcome.metrics = m;
  std::ofstream(dir + "/metrics.json") << m.dump(2) << "\n";
  WriteSeries(dir + "/series.csv", config, samples);
  {
    std::ofstream out(dir + "/plans.csv");
    out << "t0,solver_status,iterations,cost,solve_ms,max_abs_x,max_abs_u,base_x0,base_y0,base_z0,base_xN,base_yN,"
           "base_zN,max_abs_x_node,max_abs_x_index,max_abs_u_node,max_abs_u_index\n";
    for (const auto& p : plans) {
      for (size_t i = 0; i < p.size(); ++i) out << (i ? "," : "") << p[i];
      out << "\n";
    }
  }
  if (options.plots) {
    const std::string script = std::string(ALMA_SCENARIO_PLOT_SCRIPT);
    if (fs::exists(script) && fs::exists("/usr/bin/python3")) {
      const std::string cmd = "/usr/bin/python3 '" + script + "' '" + dir + "' > '" + dir + "/plot.log' 2>&1";
      if (std::system(cmd.c_str()) != 0 && !options.quiet)
        std::fprintf(stderr, "alma scenario: plots not written (see %s/plot.log)\n", dir.c_str());
    }
  }
  return outcome;
}

}  // namespace alma::scenario
