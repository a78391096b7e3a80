// Whole-body controller formulation (thesis sec. 2.4, refs [20, 21]); see whole_body_controller.hpp.
#include "alma/wbc/whole_body_controller.hpp"

#include "alma/model/algorithms.hpp"

#include <Eigen/Geometry>

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace alma::wbc {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
using Clock = std::chrono::steady_clock;
double Us(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::micro>(b - a).count(); }

std::vector<std::string> ResolveContacts(const model::Model& model, const WbcConfig& config) {
  std::vector<std::string> names =
      config.contact_frames.empty() ? model::DefaultContactFrames(model) : config.contact_frames;
  for (const std::string& n : names) {
    if (!model.HasFrame(n)) {
      throw std::invalid_argument("WbcConfig.contact_frames: frame '" + n + "' is not in the model '" +
                                  model.source() + "'");
    }
  }
  if (names.empty()) throw std::invalid_argument("WbcConfig.contact_frames: the model has no contact frames");
  return names;
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Rotation vector of R (axis * angle), |angle| <= pi.
Eigen::Vector3d RotationLog(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}
}  // namespace

std::vector<int> ArmJoints(const model::Model& model) {
  std::vector<int> arm;
  for (int j = 0; j < model.nj(); ++j) {
    if (model.joint_names()[j].rfind("ARM_", 0) == 0) arm.push_back(j);
  }
  return arm;
}

const char* ToString(WbcStatus status) {
  switch (status) {
    case WbcStatus::Ok: return "ok";
    case WbcStatus::HoldingLast: return "holding_last";
    case WbcStatus::Fault: return "fault";
    case WbcStatus::RejectedInput: return "rejected_input";
  }
  return "unknown";
}

WbcReference WbcReference::Zero(int n_j, int n_c) {
  WbcReference r;
  r.q_j.setZero(n_j);
  r.qd_j.setZero(n_j);
  r.qdd_j.setZero(n_j);
  r.contact_mode.assign(n_c, ContactMode::Free);
  r.contact_position.setZero(3, n_c);
  r.contact_velocity.setZero(3, n_c);
  r.contact_acceleration.setZero(3, n_c);
  r.contact_force.setZero(3, n_c);
  return r;
}

std::vector<HqpTaskSpec> WbcTaskSpecs(int nv, int nj, int nc, int n_arm, const WbcConfig& c) {
  const int nx = nv + 3 * nc;
  return {
      {"floating_base_eom", 0, 6, 0, 1.0, false, c.hard_priority0_equalities},
      {"stance_no_motion", 0, 3 * nc, 0, 1.0, false, c.hard_priority0_equalities},
      {"free_contact_zero_force", 0, 3 * nc, 0, 1.0, false, c.hard_priority0_equalities},
      {"torque_limits", 0, 0, 2 * nj, 1.0, true},
      {"friction_cones", 0, 0, 6 * nc, 1.0, true},
      {"manipulation_force_box", 0, 0, 6 * nc, 1.0, true},
      {"base_motion", 1, 6, 0, c.base_weight},
      {"swing_contacts", 1, 3 * nc, 0, c.swing_weight},
      {"arm_motion", 1, n_arm, 0, c.arm_weight},
      {"contact_force_tracking", 2, 3 * nc, 0, c.force_weight},
      {"manipulation_force_tracking", 2, 3 * nc, 0, c.manipulation_force_weight},
      {"regularization", 2, nx, 0, c.regularization_weight},
  };
}

WholeBodyController::WholeBodyController(const model::Model& model, const WbcConfig& config)
    : model_(model),
      config_(config),
      data_(model),
      contact_names_(ResolveContacts(model, config)),
      arm_joints_(ArmJoints(model)),
      nq_(model.nq()),
      nv_(model.nv()),
      nj_(model.nj()),
      nc_(static_cast<int>(contact_names_.size())),
      nx_(model.nv() + 3 * nc_),
      hqp_(nx_, WbcTaskSpecs(nv_, nj_, nc_, static_cast<int>(arm_joints_.size()), config), config.hqp) {
  if (!model.floating_base()) throw std::invalid_argument("WholeBodyController: the model needs a floating base");
  if (!(config.friction_coefficient > 0.0)) {
    throw std::invalid_argument("WbcConfig.friction_coefficient: expected > 0");
  }
  if (config.max_consecutive_failures < 1) {
    throw std::invalid_argument("WbcConfig.max_consecutive_failures: expected >= 1");
  }
  for (const std::string& n : contact_names_) {
    contact_frames_.push_back(model.FrameIndex(n));
    contact_is_foot_.push_back(EndsWith(n, "_FOOT"));
  }
  base_frame_ = model.FrameIndex(model.bodies()[0].name);
  tau_max_ = config.torque_limit_scale * model.effort_limit();
  for (int j = 0; j < nj_; ++j) {
    if (!std::isfinite(tau_max_(j)) || tau_max_(j) <= 0.0) tau_max_(j) = kInf;
  }
  const auto gains = [&](const Eigen::VectorXd& g, double fallback, const char* key) {
    if (g.size() == 0) return Eigen::VectorXd::Constant(nj_, fallback).eval();
    if (g.size() != nj_ || !g.allFinite() || (g.array() < 0.0).any()) {
      throw std::invalid_argument(std::string("WbcConfig.") + key + ": expected " + std::to_string(nj_) +
                                  " finite non-negative gains (one per joint), got " + std::to_string(g.size()));
    }
    return g;
  };
  joint_kp_ = gains(config.joint_kp, 0.0, "joint_kp");
  joint_kd_ = gains(config.joint_kd, 2.0, "joint_kd");
  t_eom_ = hqp_.TaskIndex("floating_base_eom");
  t_stance_ = hqp_.TaskIndex("stance_no_motion");
  t_free_ = hqp_.TaskIndex("free_contact_zero_force");
  t_torque_ = hqp_.TaskIndex("torque_limits");
  t_friction_ = hqp_.TaskIndex("friction_cones");
  t_manip_box_ = hqp_.TaskIndex("manipulation_force_box");
  t_base_ = hqp_.TaskIndex("base_motion");
  t_swing_ = hqp_.TaskIndex("swing_contacts");
  t_arm_ = hqp_.TaskIndex("arm_motion");
  t_force_ = hqp_.TaskIndex("contact_force_tracking");
  t_manip_force_ = hqp_.TaskIndex("manipulation_force_tracking");
  eom_scale_ = model.total_mass() * 9.81;
  force_scale_ = eom_scale_ / 4.0;
  // Weights are given per N^2: in y = f / f_s units they scale with f_s^2.
  hqp_.task(t_force_).weight = config.force_weight * force_scale_ * force_scale_;
  hqp_.task(t_manip_force_).weight = config.manipulation_force_weight * force_scale_ * force_scale_;
  t_reg_ = hqp_.TaskIndex("regularization");
  Jc_.assign(nc_, Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, nv_));
  Jb_.setZero(6, nv_);
  bias_c_.setZero(3, nc_);
  x_.setZero(nx_);
  res_.setZero(std::max(6, 3 * nc_));
  tau_.setZero(nj_);
  last_tau_.setZero(nj_);
  last_q_des_.setZero(nj_);
  last_qd_des_.setZero(nj_);
}

WbcCommand WholeBodyController::MakeCommand() const {
  WbcCommand c;
  c.tau_ff.setZero(nj_);
  c.q_des.setZero(nj_);
  c.qd_des.setZero(nj_);
  c.kp.setZero(nj_);
  c.kd.setZero(nj_);
  return c;
}

void WholeBodyController::Reset() {
  failures_ = 0;
  fault_ = false;
  have_last_ = false;
  rejection_ = "";
}

bool WholeBodyController::CheckInput(const Eigen::VectorXd& q, const Eigen::VectorXd& v, const WbcReference& r) {
  const auto reject = [&](const char* why) {
    rejection_ = why;
    return false;
  };
  if (q.size() != nq_ || v.size() != nv_) return reject("state: q or v has the wrong size");
  if (!q.allFinite()) return reject("state.q: non-finite value");
  if (!v.allFinite()) return reject("state.v: non-finite value");
  const double qn = q.segment<4>(3).norm();
  if (qn < 0.9 || qn > 1.1) return reject("state.q: base quaternion is not unit length");
  if (v.head<3>().norm() > config_.max_base_speed) return reject("state.v: base speed out of range");
  if (v.segment<3>(3).norm() > config_.max_base_speed) return reject("state.v: base angular speed out of range");
  const Eigen::VectorXd& lo = model_.lower_position_limit();
  const Eigen::VectorXd& hi = model_.upper_position_limit();
  const double margin = config_.position_limit_margin;
  for (int j = 0; j < nj_; ++j) {
    if (std::abs(v(6 + j)) > config_.max_joint_speed) return reject("state.v: joint speed out of range");
    if (q(7 + j) < lo(j) - margin || q(7 + j) > hi(j) + margin) return reject("state.q: joint outside its limits");
  }
  if (r.q_j.size() != nj_ || r.qd_j.size() != nj_ || r.qdd_j.size() != nj_) {
    return reject("reference: q_j, qd_j or qdd_j has the wrong size");
  }
  if (static_cast<int>(r.contact_mode.size()) != nc_ || r.contact_position.cols() != nc_ ||
      r.contact_velocity.cols() != nc_ || r.contact_acceleration.cols() != nc_ || r.contact_force.cols() != nc_) {
    return reject("reference: contact arrays have the wrong size");
  }
  if (!r.base_position.allFinite() || !r.base_orientation.coeffs().allFinite() ||
      !r.base_linear_velocity.allFinite() || !r.base_angular_velocity.allFinite() ||
      !r.base_linear_acceleration.allFinite() || !r.base_angular_acceleration.allFinite()) {
    return reject("reference: non-finite base value");
  }
  const double rn = r.base_orientation.norm();
  if (rn < 0.9 || rn > 1.1) return reject("reference: base orientation is not a unit quaternion");
  if (!r.q_j.allFinite() || !r.qd_j.allFinite() || !r.qdd_j.allFinite()) {
    return reject("reference: non-finite joint value");
  }
  if (!r.contact_position.allFinite() || !r.contact_velocity.allFinite() || !r.contact_acceleration.allFinite() ||
      !r.contact_force.allFinite()) {
    return reject("reference: non-finite contact value");
  }
  if (r.base_linear_velocity.norm() > config_.max_base_speed) return reject("reference: base speed out of range");
  for (int j = 0; j < nj_; ++j) {
    if (r.q_j(j) < lo(j) - margin || r.q_j(j) > hi(j) + margin) {
      return reject("reference.q_j: joint outside its limits");
    }
    if (std::abs(r.qd_j(j)) > config_.max_joint_speed) return reject("reference.qd_j: joint speed out of range");
  }
  for (int c = 0; c < nc_; ++c) {
    const int mode = static_cast<int>(r.contact_mode[c]);
    if (mode < 0 || mode > 2) return reject("reference.contact_mode: unknown mode");
    if (r.contact_force.col(c).norm() > config_.max_reference_force) {
      return reject("reference.contact_force: force out of range");
    }
  }
  rejection_ = "";
  return true;
}

void WholeBodyController::BuildTasks(const Eigen::VectorXd& q, const Eigen::VectorXd& v, const WbcReference& r) {
  using model::Crba;
  model::Crba(model_, data_, q);
  model::NonlinearEffects(model_, data_, q, v);
  model::ForwardKinematics(model_, data_, q, v);
  const Eigen::MatrixXd& M = data_.M;
  const Eigen::VectorXd& h = data_.nle;
  for (int c = 0; c < nc_; ++c) {
    model::FrameJacobian(model_, data_, contact_frames_[c], Jc_[c]);
    bias_c_.col(c) = model::FrameClassicalAccelerationBias(model_, data_, contact_frames_[c]).head<3>();
  }
  model::FrameJacobian(model_, data_, base_frame_, Jb_);
  const Eigen::Matrix<double, 6, 1> base_bias = model::FrameClassicalAccelerationBias(model_, data_, base_frame_);
  const Eigen::Matrix<double, 6, 1> base_vel = model::FrameVelocity(model_, data_, base_frame_);

  int n_stance = 0, n_free = 0, n_manip = 0, n_swing = 0;
  for (int c = 0; c < nc_; ++c) {
    n_stance += r.contact_mode[c] == ContactMode::Stance;
    n_free += r.contact_mode[c] == ContactMode::Free;
    n_manip += r.contact_mode[c] == ContactMode::Manipulation;
    n_swing += r.contact_mode[c] == ContactMode::Free && contact_is_foot_[c];
  }
  const int fv = nv_;  // first force column

  // Priority 0: floating-base rows of the equations of motion  M_b vdot - sum J_c,b' f_c = -b_b.
  HqpTask& eom = hqp_.task(t_eom_);
  eom.SetSizes(6, 0);
  eom.A().setZero();
  const double fs = force_scale_, es = 1.0 / eom_scale_;
  eom.A().leftCols(nv_) = es * M.topRows(6);
  for (int c = 0; c < nc_; ++c) {
    eom.A().block(0, fv + 3 * c, 6, 3) = (-es * fs) * Jc_[c].topLeftCorner(3, 6).transpose();
  }
  eom.b() = -es * h.head(6);

  // Stance contacts do not move: J_c vdot = -Jdot_c v.  Free contacts carry no force.
  HqpTask& stance = hqp_.task(t_stance_);
  stance.SetSizes(3 * n_stance, 0);
  stance.A().setZero();
  HqpTask& free = hqp_.task(t_free_);
  free.SetSizes(3 * n_free, 0);
  free.A().setZero();
  free.b().setZero();
  HqpTask& cone = hqp_.task(t_friction_);
  cone.SetSizes(0, 6 * n_stance);
  cone.C().setZero();
  HqpTask& box = hqp_.task(t_manip_box_);
  box.SetSizes(0, 6 * n_manip);
  box.C().setZero();
  HqpTask& swing = hqp_.task(t_swing_);
  swing.SetSizes(3 * n_swing, 0);
  swing.A().setZero();
  HqpTask& force = hqp_.task(t_force_);
  force.SetSizes(3 * n_stance, 0);
  force.A().setZero();
  HqpTask& manip_force = hqp_.task(t_manip_force_);
  manip_force.SetSizes(3 * n_manip, 0);
  manip_force.A().setZero();
  const double mu = config_.friction_coefficient;
  int is = 0, ifr = 0, im = 0, isw = 0;
  for (int c = 0; c < nc_; ++c) {
    const int col = fv + 3 * c;
    switch (r.contact_mode[c]) {
      case ContactMode::Stance: {
        stance.A().block(3 * is, 0, 3, nv_) = Jc_[c].topRows(3);
        stance.b().segment<3>(3 * is) = -bias_c_.col(c);
        // Pyramid (normal +z of I):  +-f_x - mu f_z <= 0, +-f_y - mu f_z <= 0, -f_z <= 0, f_z <= f_max.
        auto C = cone.C().middleRows(6 * is, 6);
        auto d = cone.d().segment<6>(6 * is);
        C(0, col) = 1.0, C(0, col + 2) = -mu;
        C(1, col) = -1.0, C(1, col + 2) = -mu;
        C(2, col + 1) = 1.0, C(2, col + 2) = -mu;
        C(3, col + 1) = -1.0, C(3, col + 2) = -mu;
        C(4, col + 2) = -1.0;
        C(5, col + 2) = 1.0;
        d << 0, 0, 0, 0, 0, config_.max_normal_force / fs;
        // Priority 2: planned ground force (f_g of (2.3)).
        force.A().block(3 * is, col, 3, 3).setIdentity();
        force.b().segment<3>(3 * is) = r.contact_force.col(c) / fs;
        ++is;
        break;
      }
      case ContactMode::Free: {
        free.A().block(3 * ifr, col, 3, 3).setIdentity();
        ++ifr;
        if (contact_is_foot_[c]) {  // priority 1: swing point  J vdot = a* + kp (p* - p) + kd (v* - v) - Jdot v
          const Eigen::Vector3d p = data_.frame_position[contact_frames_[c]];
          const Eigen::Vector3d vel = Jc_[c].topRows(3) * v;
          swing.A().block(3 * isw, 0, 3, nv_) = Jc_[c].topRows(3);
          swing.b().segment<3>(3 * isw) = r.contact_acceleration.col(c) +
                                          config_.swing_kp * (r.contact_position.col(c) - p) +
                                          config_.swing_kd * (r.contact_velocity.col(c) - vel) - bias_c_.col(c);
          ++isw;
        }
        break;
      }
      case ContactMode::Manipulation: {
        auto C = box.C().middleRows(6 * im, 6);
        for (int k = 0; k < 3; ++k) {
          C(2 * k, col + k) = 1.0;
          C(2 * k + 1, col + k) = -1.0;
        }
        box.d().segment<6>(6 * im).setConstant(config_.max_manipulation_force / fs);
        // Priority 2: planned manipulation force (f_m of (2.3)), tracked directly (large weight).
        manip_force.A().block(3 * im, col, 3, 3).setIdentity();
        manip_force.b().segment<3>(3 * im) = r.contact_force.col(c) / fs;
        ++im;
        break;
      }
    }
  }

  // Torque limits: tau = M_j vdot + b_j - sum J_c,j' f_c,  -tau_max <= tau <= tau_max.
  HqpTask& torque = hqp_.task(t_torque_);
  torque.SetSizes(0, 2 * nj_);
  auto Ct = torque.C();
  Ct.topRows(nj_).leftCols(nv_) = M.bottomRows(nj_);
  for (int c = 0; c < nc_; ++c) {
    Ct.topRows(nj_).middleCols(fv + 3 * c, 3) = -fs * Jc_[c].topRows(3).rightCols(nj_).transpose();
  }
  Ct.bottomRows(nj_) = -Ct.topRows(nj_);
  torque.d().head(nj_) = tau_max_ - h.tail(nj_);
  torque.d().tail(nj_) = tau_max_ + h.tail(nj_);

  // Priority 1: base motion  J_B vdot = a* + PD - Jdot_B v.
  HqpTask& base = hqp_.task(t_base_);
  base.SetSizes(6, 0);
  base.A().setZero();
  base.A().leftCols(nv_) = Jb_;
  const Eigen::Vector3d pb = data_.frame_position[base_frame_];
  const Eigen::Matrix3d Rb = data_.frame_rotation[base_frame_];
  const Eigen::Matrix3d R_ref = r.base_orientation.normalized().toRotationMatrix();
  base.b().head<3>() = r.base_linear_acceleration + config_.base_kp_lin * (r.base_position - pb) +
                       config_.base_kd_lin * (r.base_linear_velocity - base_vel.head<3>()) - base_bias.head<3>();
  base.b().tail<3>() = r.base_angular_acceleration + config_.base_kp_ang * RotationLog(R_ref * Rb.transpose()) +
                       config_.base_kd_ang * (r.base_angular_velocity - base_vel.tail<3>()) - base_bias.tail<3>();

  // Arm joints: vdot_j = qdd* + kp (q* - q) + kd (qd* - qd).
  HqpTask& arm = hqp_.task(t_arm_);
  const int na = static_cast<int>(arm_joints_.size());
  arm.SetSizes(na, 0);
  arm.A().setZero();
  for (int k = 0; k < na; ++k) {
    const int j = arm_joints_[k];
    arm.A()(k, 6 + j) = 1.0;
    arm.b()(k) = r.qdd_j(j) + config_.arm_kp * (r.q_j(j) - q(7 + j)) + config_.arm_kd * (r.qd_j(j) - v(6 + j));
  }

  // Regularisation of x.
  HqpTask& reg = hqp_.task(t_reg_);
  reg.SetSizes(nx_, 0);
  reg.A().setIdentity();
  reg.b().setZero();
}

void WholeBodyController::Damping(const Eigen::VectorXd& q, WbcCommand& command) const {
  command.tau_ff.setZero();
  if (q.size() == nq_ && q.tail(nj_).allFinite()) {
    command.q_des = q.tail(nj_);
  } else {
    command.q_des.setZero();
  }
  command.qd_des.setZero();
  command.kp.setZero();
  command.kd.setConstant(config_.damping_kd);
}

WbcStatus WholeBodyController::Update(const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                                      const WbcReference& reference, WbcCommand& command) {
  if (command.tau_ff.size() != nj_ || command.q_des.size() != nj_ || command.qd_des.size() != nj_ ||
      command.kp.size() != nj_ || command.kd.size() != nj_) {
    rejection_ = "command: not sized by MakeCommand()";
    return WbcStatus::RejectedInput;
  }
  const Clock::time_point t0 = Clock::now();
  timing_ = WbcTiming{};
  if (fault_) {
    Damping(q, command);
    return WbcStatus::Fault;
  }
  if (!CheckInput(q, v, reference)) {
    Damping(q, command);
    return WbcStatus::RejectedInput;
  }
  BuildTasks(q, v, reference);
  const Clock::time_point t1 = Clock::now();
  const QpStatus st = hqp_.Solve(config_.mode);
  const Clock::time_point t2 = Clock::now();
  timing_.model_us = Us(t0, t1);
  timing_.qp_us = Us(t1, t2);
  bool ok = st == QpStatus::Optimal && hqp_.result().x.allFinite();
  if (ok) {
    // Priority 0 must hold: the equalities are least-squares objectives of level 0 (Bellicoso et al.), so an
    // unachievable physics shows up as a residual, not as an infeasible QP.
    const Eigen::VectorXd& y = hqp_.result().x;
    double residual = 0.0;
    for (int t : {t_eom_, t_stance_, t_free_}) {
      const HqpTask& task = hqp_.task(t);
      const int m = task.m_eq();
      if (m == 0) continue;
      res_.head(m).noalias() = task.A() * y;
      res_.head(m) -= task.b();
      residual = std::max(residual, res_.head(m).lpNorm<Eigen::Infinity>());
    }
    ok = residual <= config_.max_priority0_residual;
  }
  if (ok) {
    x_.head(nv_) = hqp_.result().x.head(nv_);
    x_.tail(3 * nc_) = force_scale_ * hqp_.result().x.tail(3 * nc_);
    // tau = M_j vdot + b_j - sum J_c,j' f_c  (joint rows of M vdot + b = S' tau + J' f).
    tau_.noalias() = data_.M.bottomRows(nj_) * x_.head(nv_);
    tau_ += data_.nle.tail(nj_);
    for (int c = 0; c < nc_; ++c) {
      tau_.noalias() -= Jc_[c].topRows(3).rightCols(nj_).transpose() * x_.segment<3>(nv_ + 3 * c);
    }
    ok = tau_.allFinite();
  }
  if (!ok) {
    ++failures_;
    if (failures_ >= config_.max_consecutive_failures) {
      fault_ = true;
      Damping(q, command);
      return WbcStatus::Fault;
    }
    if (have_last_) {
      command.tau_ff = last_tau_;
      command.q_des = last_q_des_;
      command.qd_des = last_qd_des_;
      command.kp = joint_kp_;
      command.kd = joint_kd_;
    } else {
      Damping(q, command);
    }
    return WbcStatus::HoldingLast;
  }
  failures_ = 0;
  command.tau_ff = tau_;
  command.q_des = reference.q_j;
  command.qd_des = reference.qd_j;
  command.kp = joint_kp_;
  command.kd = joint_kd_;
  last_tau_ = tau_;
  last_q_des_ = reference.q_j;
  last_qd_des_ = reference.qd_j;
  have_last_ = true;
  timing_.total_us = Us(t0, Clock::now());
  return WbcStatus::Ok;
}

}  // namespace alma::wbc
