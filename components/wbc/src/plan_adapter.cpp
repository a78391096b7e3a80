#include "alma/wbc/plan_adapter.hpp"

#include "alma/model/algorithms.hpp"
#include "alma/planner/euler.hpp"
#include "alma/planner/layout.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace alma::wbc {

namespace {

constexpr double kPi = 3.14159265358979323846;

/// Wraps an angle difference into (-pi, pi].
double WrapAngle(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a < 0.0) a += 2.0 * kPi;
  return a - kPi;
}

bool AllFinite(const double* p, size_t n) {
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(p[i])) return false;
  return true;
}

int ContactIndex(const std::vector<std::string>& frames, const std::string& name, const char* what) {
  const auto it = std::find(frames.begin(), frames.end(), name);
  if (it == frames.end()) {
    std::string known;
    for (const auto& f : frames) known += (known.empty() ? "" : ", ") + f;
    throw std::invalid_argument(std::string("plan adapter: ") + what + " '" + name +
                                "' is not a contact frame of the WBC (contacts: " + known + ")");
  }
  return static_cast<int>(it - frames.begin());
}

}  // namespace

const char* ToString(PlanStatus status) {
  switch (status) {
    case PlanStatus::Ok: return "ok";
    case PlanStatus::NoPlan: return "no plan";
    case PlanStatus::BadDimensions: return "bad dimensions";
    case PlanStatus::NonFinite: return "non-finite values";
    case PlanStatus::FutureStamp: return "plan stamped in the future";
    case PlanStatus::Stale: return "stale plan";
  }
  return "unknown";
}

PlanAdapter::PlanAdapter(const model::Model& model, const PlanAdapterConfig& config,
                         const std::vector<std::string>& wbc_contact_frames)
    : model_(model), config_(config), data_(model) {
  nj_ = config.num_joints;
  if (nj_ != model.nj())
    throw std::invalid_argument("plan adapter: num_joints " + std::to_string(nj_) + " differs from the model's " +
                                std::to_string(model.nj()) + " joints");
  if (!model.floating_base()) throw std::invalid_argument("plan adapter: the model needs a floating base");
  for (int d : config.object_dofs)
    if (d <= 0) throw std::invalid_argument("plan adapter: object_dofs entries must be positive");
  if (!(config.max_age_s > 0.0) || !(config.max_lead_s >= 0.0))
    throw std::invalid_argument("plan adapter: max_age_s must be > 0 and max_lead_s >= 0");
  ng_ = static_cast<int>(config.foot_frames.size());
  nmp_ = static_cast<int>(config.manipulation_frames.size());
  if (ng_ > 8) throw std::invalid_argument("plan adapter: at most 8 feet (foot_contact is one octet)");
  if (config.previous_arm_velocities < 0 || config.previous_arm_velocities > nj_)
    throw std::invalid_argument("plan adapter: previous_arm_velocities must be in [0, num_joints]");
  const planner::Layout layout(nj_, ng_, nmp_, config.object_dofs, config.previous_arm_velocities);
  nobj_ = layout.NumObjects();
  ncio_ = layout.NumPairs();
  if (ncio_ > 8) throw std::invalid_argument("plan adapter: at most 8 manipulation pairs (manip_contact is one octet)");
  nx_ = layout.nx();
  nu_ = layout.nu();
  nc_ = static_cast<int>(wbc_contact_frames.size());
  for (const auto& f : config.foot_frames) foot_contact_.push_back(ContactIndex(wbc_contact_frames, f, "foot frame"));
  for (const auto& f : config.manipulation_frames) ContactIndex(wbc_contact_frames, f, "manipulation frame");
  for (int k = 0; k < ncio_; ++k)
    pair_contact_.push_back(
        ContactIndex(wbc_contact_frames, config.manipulation_frames[layout.PairPoint(k)], "manipulation frame"));
  for (const auto& f : wbc_contact_frames) contact_frame_.push_back(model.FrameIndex(f));
  x_ = Eigen::VectorXd::Zero(nx_);
  x_next_ = Eigen::VectorXd::Zero(nx_);
  x_meas_ = Eigen::VectorXd::Zero(nx_);
  dx_ = Eigen::VectorXd::Zero(nx_);
  u_ = Eigen::VectorXd::Zero(nu_);
  start_velocity_ = Eigen::VectorXd::Zero(nj_);
  arm_joints_ = ArmJoints(model);
  q_plan_ = model.Neutral();
  v_plan_ = Eigen::VectorXd::Zero(model.nv());
}

PlanStatus PlanAdapter::Validate(const PlanView& p) {
  reason_ = "";
  if (p.nx != nx_) return Fail(PlanStatus::BadDimensions, "MpcPlan.nx differs from the configured planner layout");
  if (p.nu != nu_) return Fail(PlanStatus::BadDimensions, "MpcPlan.nu differs from the configured planner layout");
  if (p.nodes < 1) return Fail(PlanStatus::BadDimensions, "MpcPlan.nodes is 0");
  const size_t n = static_cast<size_t>(p.nodes);
  if (!p.x || p.x_size < n * nx_) return Fail(PlanStatus::BadDimensions, "MpcPlan.x shorter than nodes * nx");
  if (!p.u || p.u_size < n * nu_) return Fail(PlanStatus::BadDimensions, "MpcPlan.u shorter than nodes * nu");
  if (!p.foot_contact || p.foot_contact_size < n)
    return Fail(PlanStatus::BadDimensions, "MpcPlan.foot_contact shorter than nodes");
  if (ncio_ > 0 && (!p.manip_contact || p.manip_contact_size < n))
    return Fail(PlanStatus::BadDimensions, "MpcPlan.manip_contact shorter than nodes");
  if (p.has_gains) {
    if (p.gain_nodes < 0 || p.gain_nodes > p.nodes)
      return Fail(PlanStatus::BadDimensions, "MpcPlan.gain_nodes outside [0, nodes]");
    if (p.gain_nodes > 0 && (!p.gains || p.gains_size < static_cast<size_t>(p.gain_nodes) * nu_ * nx_))
      return Fail(PlanStatus::BadDimensions, "MpcPlan.gains shorter than gain_nodes * nu * nx");
  }
  if (!std::isfinite(p.dt) || !(p.dt > 0.0)) return Fail(PlanStatus::NonFinite, "MpcPlan.dt not a positive finite number");
  if (!AllFinite(p.x, n * nx_)) return Fail(PlanStatus::NonFinite, "MpcPlan.x has a non-finite value");
  if (!AllFinite(p.u, n * nu_)) return Fail(PlanStatus::NonFinite, "MpcPlan.u has a non-finite value");
  if (p.has_gains && p.gain_nodes > 0 && !AllFinite(p.gains, static_cast<size_t>(p.gain_nodes) * nu_ * nx_))
    return Fail(PlanStatus::NonFinite, "MpcPlan.gains has a non-finite value");
  return PlanStatus::Ok;
}

void PlanAdapter::MeasuredState(const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Eigen::VectorXd& x_plan,
                                Eigen::VectorXd& x_out) {
  using L = planner::Layout;
  model::CentroidalMomentumMatrix(model_, data_, q);
  x_out.segment<6>(L::kMomentum).noalias() = data_.Ag * v;  // h_com = A(q) v (2.6)
  x_out.segment<3>(L::kBasePosition) = q.head<3>();
  const Eigen::Matrix3d R = Eigen::Quaterniond(q(6), q(3), q(4), q(5)).normalized().toRotationMatrix();
  // ZYX: R = Rz(yaw) Ry(pitch) Rx(roll).
  x_out(L::kBaseEuler + 0) = std::atan2(R(1, 0), R(0, 0));
  x_out(L::kBaseEuler + 1) = std::asin(std::max(-1.0, std::min(1.0, -R(2, 0))));
  x_out(L::kBaseEuler + 2) = std::atan2(R(2, 1), R(2, 2));
  x_out.segment(L::kJoints, nj_) = q.segment(7, nj_);
  const int objects = nx_ - (L::kJoints + nj_);
  if (objects > 0) x_out.tail(objects) = x_plan.tail(objects);
}

PlanStatus PlanAdapter::Evaluate(const PlanView& p, uint64_t t_ns, const Eigen::VectorXd* q,
                                 const Eigen::VectorXd* v, WbcReference& ref) {
  using L = planner::Layout;
  reason_ = "";
  const double s = t_ns >= p.t0_ns ? static_cast<double>(t_ns - p.t0_ns) * 1e-9
                                   : -static_cast<double>(p.t0_ns - t_ns) * 1e-9;
  if (s < -config_.max_lead_s) return Fail(PlanStatus::FutureStamp, "MpcPlan.t0_ns is ahead of the controller clock");
  const double horizon = (p.nodes - 1) * p.dt;
  if (s > horizon) return Fail(PlanStatus::Stale, "controller time beyond the plan horizon");
  if (s > config_.max_age_s) return Fail(PlanStatus::Stale, "plan older than the stale-plan timeout");
  const double sc = std::max(0.0, s);
  // Node k and fraction a; a single-node plan is held.
  if (p.nodes == 1) {
    k_ = 0;
    a_ = 0.0;
  } else {
    k_ = std::min(static_cast<int>(std::floor(sc / p.dt)), p.nodes - 2);
    a_ = std::min(1.0, sc / p.dt - k_);
  }
  const int k1 = std::min(k_ + 1, p.nodes - 1);
  const Eigen::Map<const Eigen::VectorXd> xk(p.x + static_cast<size_t>(k_) * nx_, nx_);
  const Eigen::Map<const Eigen::VectorXd> xk1(p.x + static_cast<size_t>(k1) * nx_, nx_);
  x_ = (1.0 - a_) * xk + a_ * xk1;
  // Yaw etc. may wrap between nodes: interpolate the wrapped difference.
  for (int i = 0; i < 3; ++i) {
    const int e = L::kBaseEuler + i;
    x_(e) = xk(e) + a_ * WrapAngle(xk1(e) - xk(e));
  }
  u_ = Eigen::Map<const Eigen::VectorXd>(p.u + static_cast<size_t>(k_) * nu_, nu_);  // zero-order hold
  if (config_.use_feedback && p.has_gains && k_ < p.gain_nodes && q && v) {
    MeasuredState(*q, *v, x_, x_meas_);
    dx_ = x_meas_ - x_;
    for (int i = 0; i < 3; ++i) dx_(L::kBaseEuler + i) = WrapAngle(dx_(L::kBaseEuler + i));
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> K(
        p.gains + static_cast<size_t>(k_) * nu_ * nx_, nu_, nx_);
    u_.noalias() += K * dx_;  // u = u_k + K_k (x - x*(t))
  }
  // Base pose and twist.
  const Eigen::Vector3d e = x_.segment<3>(L::kBaseEuler);
  const Eigen::Matrix3d R = planner::RotationZyx<double>(e);
  ref.base_position = x_.segment<3>(L::kBasePosition);
  ref.base_orientation = Eigen::Quaterniond(R).normalized();
  if (k1 > k_) {
    ref.base_linear_velocity = (xk1.segment<3>(L::kBasePosition) - xk.segment<3>(L::kBasePosition)) / p.dt;
    Eigen::Vector3d de;
    for (int i = 0; i < 3; ++i) de(i) = WrapAngle(xk1(L::kBaseEuler + i) - xk(L::kBaseEuler + i)) / p.dt;
    ref.base_angular_velocity = planner::EulerRateToOmega<double>(e) * de;
  } else {
    ref.base_linear_velocity.setZero();
    ref.base_angular_velocity.setZero();
  }
  ref.base_linear_acceleration.setZero();
  ref.base_angular_acceleration.setZero();
  // Joints: q_j interpolated, qd_j = v_j of u*(t) (2.3), accelerations zero.
  const int jv = 3 * ng_ + 3 * ncio_;  // Layout::JointVelocity()
  ref.q_j = x_.segment(L::kJoints, nj_);
  ref.qd_j = u_.segment(jv, nj_);
  ref.qdd_j.setZero();
  if (config_.joint_acceleration_feedforward) {
    // v_j,k is the joint velocity of node k's Euler step of (2.3), and the planner pairs it with the state at the
    // end of the step (the held ball's velocity at t_k+1, v_a,prev of node k + 1). So the hold ramps the velocity
    // from v_j,k-1 at t_k to v_j,k at t_k+1, qdd_j* = (v_j,k - v_j,k-1) / dt: the arm's velocity at each node is
    // the one the plan predicts there, and the plan's next update measures v_a,prev as predicted. v_j,-1 is the
    // plan's v_a,prev for the arm joints (the measured velocity it started from), v_j,0 for the others.
    const auto v_at = [&](int k) {
      return Eigen::Map<const Eigen::VectorXd>(p.u + static_cast<size_t>(k) * nu_ + jv, nj_);
    };
    if (k_ > 0) {
      start_velocity_ = v_at(k_ - 1);
    } else {
      start_velocity_ = v_at(0);
      for (size_t s = 0; s < arm_joints_.size() && static_cast<int>(s) < config_.previous_arm_velocities; ++s)
        start_velocity_(arm_joints_[s]) = p.x[nx_ - config_.previous_arm_velocities + static_cast<int>(s)];
    }
    ref.qdd_j = (v_at(k_) - start_velocity_) / p.dt;
    ref.qd_j = start_velocity_ + a_ * p.dt * ref.qdd_j;
  }
  // Contacts: default Free with zero force.
  for (int c = 0; c < nc_; ++c) ref.contact_mode[c] = ContactMode::Free;
  ref.contact_force.setZero();
  ref.contact_acceleration.setZero();
  const uint8_t feet = p.foot_contact[k_];
  for (int i = 0; i < ng_; ++i) {
    const int c = foot_contact_[i];
    if (feet & (1u << i)) {
      ref.contact_mode[c] = ContactMode::Stance;
      ref.contact_force.col(c) = u_.segment<3>(3 * i);  // f_g of foot i
    }
  }
  const uint8_t manip = ncio_ > 0 ? p.manip_contact[k_] : 0;
  for (int k = 0; k < ncio_; ++k) {
    if (!(manip & (1u << k))) continue;
    const int c = pair_contact_[k];
    if (ref.contact_mode[c] == ContactMode::Stance) continue;  // a foot already in ground contact
    ref.contact_mode[c] = ContactMode::Manipulation;
    ref.contact_force.col(c) += u_.segment<3>(3 * ng_ + 3 * k);  // f_m of pair k; pairs on one frame add up
  }
  // Planned contact positions/velocities: forward kinematics of q*(t), v*(t) (used by the WBC for Free feet).
  q_plan_.head<3>() = ref.base_position;
  q_plan_(3) = ref.base_orientation.x();
  q_plan_(4) = ref.base_orientation.y();
  q_plan_(5) = ref.base_orientation.z();
  q_plan_(6) = ref.base_orientation.w();
  q_plan_.segment(7, nj_) = ref.q_j;
  v_plan_.head<3>() = ref.base_linear_velocity;
  v_plan_.segment<3>(3) = ref.base_angular_velocity;
  v_plan_.segment(6, nj_) = ref.qd_j;
  model::ForwardKinematics(model_, data_, q_plan_, v_plan_);
  for (int c = 0; c < nc_; ++c) {
    ref.contact_position.col(c) = data_.frame_position[contact_frame_[c]];
    ref.contact_velocity.col(c) = model::FrameVelocity(model_, data_, contact_frame_[c]).head<3>();
  }
  if (config_.acceleration_feedforward) {
    // Planned momentum rate (2.5): hdot* = [m g + sum_i f_i; sum_i (r_i - r_G) x f_i] over f_g and f_m of u*(t),
    // at the planned configuration; then A_b vdot_b = hdot* (world-aligned base twist, docs/notation.md).
    model::CentroidalMomentumMatrix(model_, data_, q_plan_);
    Eigen::Matrix<double, 6, 1> hdot;
    hdot.head<3>() = model_.total_mass() * model_.gravity();
    hdot.tail<3>().setZero();
    auto add = [&](const Eigen::Vector3d& position, const Eigen::Vector3d& force) {
      hdot.head<3>() += force;
      hdot.tail<3>() += (position - data_.com).cross(force);
    };
    for (int i = 0; i < ng_; ++i) add(ref.contact_position.col(foot_contact_[i]), u_.segment<3>(3 * i));
    for (int k = 0; k < ncio_; ++k)
      add(ref.contact_position.col(pair_contact_[k]), u_.segment<3>(3 * ng_ + 3 * k));
    const Eigen::Matrix<double, 6, 6> Ab = data_.Ag.leftCols<6>();
    const Eigen::Matrix<double, 6, 1> vdot_b = Ab.partialPivLu().solve(hdot);
    ref.base_linear_acceleration = vdot_b.head<3>();
    ref.base_angular_acceleration = vdot_b.tail<3>();
  }
  if (!ref.base_position.allFinite() || !ref.base_linear_velocity.allFinite() ||
      !ref.base_angular_velocity.allFinite() || !ref.qd_j.allFinite() || !ref.qdd_j.allFinite() || !ref.contact_force.allFinite() ||
      !ref.contact_position.allFinite() || !ref.base_linear_acceleration.allFinite() ||
      !ref.base_angular_acceleration.allFinite())
    return Fail(PlanStatus::NonFinite, "evaluated reference not finite");
  return PlanStatus::Ok;
}

}  // namespace alma::wbc
