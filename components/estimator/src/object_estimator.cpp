// Open-loop object estimator: integrates the planner's object model (2.8) under the applied contact forces (2.18).
#include "alma/estimator/object_estimator.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>

#include <Eigen/Cholesky>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace alma::estimator {

Eigen::Vector3d ResolveAlong(const ForceEquation& equation, const Eigen::Vector3d& d) {
  const Eigen::Matrix3d A = equation.A();
  const double eps = 1e-6 * A.trace();
  if (!A.allFinite() || !equation.tau.allFinite() || !(eps > 0.0) || !std::isfinite(eps)) {
    return Eigen::Vector3d::Zero();
  }
  const Eigen::Matrix3d M = A + eps * (Eigen::Matrix3d::Identity() - d * d.transpose());
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(M);
  if (!lu.isInvertible()) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d f = lu.solve(equation.b());
  return f.allFinite() ? f : Eigen::Vector3d::Zero();
}

bool SeesEveryDirection(const ForceEquation& equation) {
  const Eigen::JacobiSVD<Eigen::Matrix<double, 3, ForceEquation::kJoints>> svd(equation.J);
  const auto& sigma = svd.singularValues();
  return sigma[0] > 0.0 && sigma[2] >= 0.05 * sigma[0];
}

bool SharedArmForces(const ForceEquation* const* equations, const Eigen::Vector3d* directions, int count,
                     Eigen::Vector3d* forces) {
  constexpr int kMaxColumns = 3 * kMaxPushes;
  if (count < 1 || count > kMaxPushes) return false;
  const Eigen::Matrix<double, ForceEquation::kJoints, 1>& tau = equations[0]->tau;  // shared by the arm frames
  // Columns: three per frame that sees every direction (J_k^T, free), one per other frame (J_k^T d_k, >= 0).
  Eigen::Matrix<double, ForceEquation::kJoints, Eigen::Dynamic, 0, ForceEquation::kJoints, kMaxColumns> G(
      ForceEquation::kJoints, 0);
  std::array<int, kMaxPushes> first{}, width{};
  int m = 0;
  for (int k = 0; k < count; ++k) {
    first[k] = m;
    width[k] = SeesEveryDirection(*equations[k]) ? 3 : 1;
    m += width[k];
  }
  G.resize(ForceEquation::kJoints, m);
  for (int k = 0; k < count; ++k) {
    if (width[k] == 3) {
      G.middleCols<3>(first[k]) = equations[k]->J.transpose();
    } else {
      G.col(first[k]).noalias() = equations[k]->J.transpose() * directions[k];  // g_k = J_k^T d_k
    }
  }
  if (!G.allFinite() || !tau.allFinite()) return false;
  std::array<bool, kMaxColumns> on{}, constrained{};
  for (int k = 0; k < count; ++k) {
    for (int j = first[k]; j < first[k] + width[k]; ++j) {
      constrained[j] = width[k] == 1;
      on[j] = G.col(j).squaredNorm() > 1e-12;
    }
  }
  // Active set: least squares on the columns still on; drop the most negative constrained push and repeat.
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxColumns, 1> x(m);
  for (int round = 0; round <= m; ++round) {
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxColumns, kMaxColumns> N(m, m);
    Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxColumns, 1> r(m);
    N.setZero();
    r.setZero();
    for (int i = 0; i < m; ++i) {
      if (!on[i]) {
        N(i, i) = 1.0;  // x_i = 0
        continue;
      }
      r[i] = G.col(i).dot(tau);
      for (int j = 0; j < m; ++j)
        if (on[j]) N(i, j) = G.col(i).dot(G.col(j));
      N(i, i) += 1e-9 * (1.0 + N(i, i));
    }
    x = N.ldlt().solve(r);
    int worst = -1;
    for (int i = 0; i < m; ++i)
      if (on[i] && constrained[i] && x[i] < 0.0 && (worst < 0 || x[i] < x[worst])) worst = i;
    if (worst < 0) break;
    on[worst] = false;
    x.setZero();
  }
  for (int k = 0; k < count; ++k) {
    forces[k] = width[k] == 3 ? Eigen::Vector3d(x.segment<3>(first[k])) : Eigen::Vector3d(x[first[k]] * directions[k]);
    if (!forces[k].allFinite()) forces[k].setZero();
  }
  return true;
}

ObjectEstimator::ObjectEstimator(std::unique_ptr<planner::ObjectModel> model, double dt, ObjectIntegrator integrator)
    : model_(model ? std::move(model) : throw std::invalid_argument("ObjectEstimator: null object model")),
      n_(model_->Dofs()),
      dt_(dt),
      integrator_(integrator) {
  if (!std::isfinite(dt) || dt <= 0.0) {
    throw std::invalid_argument("ObjectEstimator: dt must be a finite number > 0, got " + std::to_string(dt));
  }
  if (n_ < 1 || n_ > kMaxDof) throw std::invalid_argument("ObjectEstimator: object DoFs out of [1, 3]");
  for (Vector* x : {&q_, &v_, &k1q_, &k1v_, &k2q_, &k2v_, &k3q_, &k3v_, &k4q_, &k4v_, &qs_, &vs_, &Q_}) {
    x->setZero(n_);
  }
  planner::ResizeFor(n_, free_);
  planner::ResizeFor(n_, pair_);
}

void ObjectEstimator::SetContactFriction(double mu) {
  if (!std::isfinite(mu) || mu < 0.0) {
    throw std::invalid_argument("ObjectEstimator: contact friction must be a finite number >= 0, got " +
                                std::to_string(mu));
  }
  friction_ = mu;
}

void ObjectEstimator::Reset(const Vector& q, const Vector& v) {
  if (q.size() != n_ || v.size() != n_) throw std::invalid_argument("ObjectEstimator::Reset: wrong size of q or v");
  q_ = q;
  v_ = v;
}

void ObjectEstimator::Acceleration(const Vector& q, const Vector& v, const planner::ContactKinematics* contacts,
                                   int count, Vector& out) {
  model_->EvaluateFree(q.data(), v.data(), free_);
  Q_.setZero();
  for (int c = 0; c < count; ++c) {
    if (!active_[c]) continue;
    if (model_->IsGeometric()) {  // the pushing normal part, fixed at the start of the step (Step)
      normal_contact_ = contacts[c];
      normal_contact_.force = normal_force_[c];
      model_->EvaluatePair(q.data(), v.data(), normal_contact_, pair_);
    } else {
      model_->EvaluatePair(q.data(), v.data(), contacts[c], pair_);
    }
    Q_ += pair_.generalized_force;  // Q = -J_o^T f (2.18)
  }
  Q_ -= free_.bias;
  out.noalias() = free_.inverse_mass * Q_;  // (2.8)
}

bool ObjectEstimator::GeometricGap(const planner::ContactKinematics& contact, double& gap) {
  model_->EvaluatePair(q_.data(), v_.data(), contact, pair_);
  // Door gap (2.13) = y - t/2 with y = y_O . d; on the mirrored side the gap is -y - t/2 = gap - 2 y. A point
  // past the panel's mid-plane is on the other side (not a contact of this robot side).
  const double y = pair_.frame_coordinates.y();
  gap = mirrored_ ? pair_.gap - 2.0 * y : pair_.gap;
  if (!model_->HasContactFrame()) return true;
  if (mirrored_ ? y > 0.0 : y < 0.0) return false;
  const Eigen::Vector2d size = model_->ContactFrameSize();
  const Eigen::Vector3d& r = pair_.frame_coordinates;  // x along the panel, z up
  return r.x() >= 0.0 && r.x() <= size.x() && r.z() >= 0.0 && r.z() <= size.y();
}

double ObjectEstimator::ContactGap(const planner::ContactKinematics& contact) {
  double gap = 0.0;
  if (!contact.position.allFinite() || !GeometricGap(contact, gap)) return std::numeric_limits<double>::infinity();
  return gap;
}

planner::PairQuantities::RowN ObjectEstimator::GapJacobian() const {
  planner::PairQuantities::RowN g = pair_.dgap_dq;
  if (mirrored_) g -= 2.0 * pair_.dframe_dq.row(1);  // gap - 2 y
  return g;
}

bool ObjectEstimator::KeepOutOfPanel(const Eigen::Vector3d& position, double radius) {
  if (!model_->HasContactFrame() || !position.allFinite() || !std::isfinite(radius) || radius < 0.0) return false;
  sphere_.position = position;
  sphere_.velocity.setZero();  // the gap only
  sphere_.force.setZero();
  constexpr double kTolerance = 1e-6;  // m
  bool moved = false;
  double gap = 0.0, turned = 0.0;
  for (int iteration = 0; iteration < 4; ++iteration) {
    if (!GeometricGap(sphere_, gap)) break;  // off the panel or on its other side
    const double depth = radius - gap;       // phi >= r (2.13)
    if (!(depth > kTolerance)) break;
    const planner::PairQuantities::RowN g = GapJacobian();
    // Near the hinge the gap hardly depends on the angle (d phi / d theta is the lever): a sphere there says little
    // about the door, and a Newton step would turn it far.
    if (!(g.norm() >= kMinLever)) break;
    const double step = std::min(depth / g.norm(), kMaxStep - turned);  // minimum-norm step to gap = r
    if (!(step > 0.0)) break;
    qs_ = q_ + (step / g.norm()) * g.transpose();
    turned += step;
    if (!qs_.allFinite()) break;
    q_ = qs_;
    moved = true;
  }
  if (!moved || !GeometricGap(sphere_, gap)) return moved;
  // The panel touches the sphere and does not move into it: the part of the object's own velocity that closes the
  // gap goes (d phi / d q v >= 0, an inelastic contact). The sphere's velocity is not given to the panel: a swinging
  // foot that meets a door stops on it, it does not throw it (the position step follows a pushing sphere).
  const planner::PairQuantities::RowN g = GapJacobian();
  const double closing = g.dot(v_);
  const double gg = g.squaredNorm();
  if (closing < 0.0 && gg > 1e-12) {
    vs_ = v_ - (closing / gg) * g.transpose();
    if (vs_.allFinite()) v_ = vs_;
  }
  return true;
}

Eigen::Vector3d ObjectEstimator::PushDirection(const Eigen::Vector3d& velocity) const {
  // The push along the panel normal (towards the robot: +y_O, mirrored -y_O) plus, while the point slides on the
  // panel, Coulomb friction against the sliding, mu |lambda| (a turning panel moves along its normal only, so the
  // point's tangential velocity is its sliding).
  const Eigen::Vector3d n = pair_.dlambda_df.transpose();
  if (!(n.squaredNorm() > 0.0)) return Eigen::Vector3d::Zero();
  Eigen::Vector3d d = (mirrored_ ? -1.0 : 1.0) * n.normalized();
  const Eigen::Vector3d slide = velocity - velocity.dot(d) * d;
  if (friction_ > 0.0 && slide.norm() > kSlidingSpeed) d = (d - friction_ * slide.normalized()).normalized();
  return d;
}

Eigen::Vector3d ObjectEstimator::ForceDirection(const planner::ContactKinematics& contact) {
  if (!model_->IsGeometric() || !contact.position.allFinite() || !contact.velocity.allFinite()) {
    return Eigen::Vector3d::Zero();
  }
  model_->EvaluatePair(q_.data(), v_.data(), contact, pair_);
  return PushDirection(contact.velocity);
}

Eigen::Vector3d ObjectEstimator::ObjectFrameCoordinates(const Eigen::Vector3d& point) {
  planner::ContactKinematics c;
  c.position = point;
  c.velocity.setZero();
  c.force.setZero();
  model_->EvaluatePair(q_.data(), v_.data(), c, pair_);
  return pair_.frame_coordinates;
}

EstimatorStatus ObjectEstimator::Step(const planner::ContactKinematics* contacts, int count, double dt,
                                      const double* max_gaps, const ForceEquation* equations) {
  if (!std::isfinite(dt) || dt > 1.0) return EstimatorStatus::kBadInput;
  if (count < 0 || count > static_cast<int>(active_.size()) || (count > 0 && contacts == nullptr)) {
    return EstimatorStatus::kBadInput;
  }
  for (int c = 0; c < count; ++c) {
    if (!contacts[c].position.allFinite() || !contacts[c].velocity.allFinite() || !contacts[c].force.allFinite()) {
      return EstimatorStatus::kBadInput;
    }
  }
  // Contact gate, evaluated once at the start of the step.
  for (int c = 0; c < count; ++c) {
    double gap = 0.0;
    bool on = GeometricGap(contacts[c], gap) && gap <= (max_gaps != nullptr ? max_gaps[c] : max_gap_);
    if (on && model_->IsGeometric()) {
      // A planar object's contact is frictionless and can only push (2.12): lambda = n . f >= 0 along the normal
      // n = d lambda / d f (on the mirrored side the push is lambda <= 0). The arm's force estimate also sees the
      // arm's own accelerations; without this a quick retraction near the panel read as a pull and the estimate
      // ran backwards. Only the normal part acts.
      const Eigen::Vector3d n = pair_.dlambda_df.transpose();
      double lambda = pair_.normal_force;
      if (equations != nullptr && equations[c].valid && n.squaredNorm() > 0.0) {
        lambda = n.dot(ResolveAlong(equations[c], PushDirection(contacts[c].velocity)));
      }
      on = mirrored_ ? lambda < 0.0 : lambda > 0.0;
      normal_force_[c] = on ? Eigen::Vector3d((lambda / n.squaredNorm()) * n) : Eigen::Vector3d::Zero();
    }
    active_[c] = on;
  }
  const double h = dt > 0.0 ? dt : dt_;
  if (integrator_ == ObjectIntegrator::kSemiImplicitEuler) {
    Acceleration(q_, v_, contacts, count, k1v_);
    vs_ = v_ + h * k1v_;
    qs_ = q_ + h * vs_;
  } else {
    // RK4 on (q, v) with qdot = v, vdot = a(q, v).
    k1q_ = v_;
    Acceleration(q_, v_, contacts, count, k1v_);
    qs_ = q_ + 0.5 * h * k1q_;
    vs_ = v_ + 0.5 * h * k1v_;
    k2q_ = vs_;
    Acceleration(qs_, vs_, contacts, count, k2v_);
    qs_ = q_ + 0.5 * h * k2q_;
    vs_ = v_ + 0.5 * h * k2v_;
    k3q_ = vs_;
    Acceleration(qs_, vs_, contacts, count, k3v_);
    qs_ = q_ + h * k3q_;
    vs_ = v_ + h * k3v_;
    k4q_ = vs_;
    Acceleration(qs_, vs_, contacts, count, k4v_);
    qs_ = q_ + (h / 6.0) * (k1q_ + 2.0 * k2q_ + 2.0 * k3q_ + k4q_);
    vs_ = v_ + (h / 6.0) * (k1v_ + 2.0 * k2v_ + 2.0 * k3v_ + k4v_);
  }
  if (!qs_.allFinite() || !vs_.allFinite()) return EstimatorStatus::kNumericalFailure;
  q_ = qs_;
  v_ = vs_;
  return EstimatorStatus::kOk;
}

}  // namespace alma::estimator
