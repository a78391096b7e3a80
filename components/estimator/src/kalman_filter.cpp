// Linear Kalman filter of the base state (see kalman_filter.hpp). Predict with the IMU acceleration, correct with
// leg kinematics; all matrices fixed-size (18 states, 28 measurements), nothing allocated in Update().
#include "alma/estimator/kalman_filter.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace alma::estimator {

const char* ToString(EstimatorStatus status) {
  switch (status) {
    case EstimatorStatus::kOk: return "ok";
    case EstimatorStatus::kBadInput: return "bad input (non-finite or out of range)";
    case EstimatorStatus::kNotInitialized: return "filter not initialized";
    case EstimatorStatus::kNumericalFailure: return "innovation covariance not positive definite";
  }
  return "unknown";
}

namespace {

void CheckPositive(double value, const char* name, bool allow_zero = false) {
  if (!std::isfinite(value) || value < 0.0 || (!allow_zero && value == 0.0)) {
    throw std::invalid_argument(std::string("estimator parameter '") + name + "': expected a finite number " +
                                (allow_zero ? ">= 0" : "> 0") + ", got " + std::to_string(value));
  }
}

template <typename Derived>
bool AllFinite(const Eigen::MatrixBase<Derived>& m) {
  return m.allFinite();
}

bool InputFinite(const KalmanInput& in) {
  if (!AllFinite(in.rotation) || !AllFinite(in.specific_force)) return false;
  for (int i = 0; i < 4; ++i) {
    if (!AllFinite(in.foot_relative_position[i]) || !AllFinite(in.foot_relative_velocity[i]) ||
        !AllFinite(in.foot_rolling_velocity[i]) || !std::isfinite(in.load_trust[i])) {
      return false;
    }
  }
  // R_IB must be a rotation (the IMU quaternion was normalized by the caller).
  return (in.rotation.transpose() * in.rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6;
}

}  // namespace

LinearKalmanFilter::LinearKalmanFilter(const KalmanParameters& p) : params_(p) {
  CheckPositive(p.dt, "dt");
  CheckPositive(p.process_position_noise, "process_position_noise", true);
  CheckPositive(p.process_velocity_noise, "process_velocity_noise");
  CheckPositive(p.process_foot_noise, "process_foot_noise");
  CheckPositive(p.measurement_foot_position_noise, "measurement_foot_position_noise");
  CheckPositive(p.measurement_foot_velocity_noise, "measurement_foot_velocity_noise");
  CheckPositive(p.measurement_foot_height_noise, "measurement_foot_height_noise");
  CheckPositive(p.swing_noise_scale, "swing_noise_scale", true);
  CheckPositive(p.contact_ramp_time, "contact_ramp_time", true);
  CheckPositive(p.velocity_outlier_gate, "velocity_outlier_gate", true);
  CheckPositive(p.initial_position_std, "initial_position_std");
  CheckPositive(p.initial_velocity_std, "initial_velocity_std");
  if (!std::isfinite(p.ground_height)) throw std::invalid_argument("estimator parameter 'ground_height': not finite");

  const double dt = p.dt;
  const Eigen::Matrix3d I3 = Eigen::Matrix3d::Identity();
  // Process model x+ = A x + B a (constant acceleration over dt).
  A_.setIdentity();
  A_.block<3, 3>(0, 3) = dt * I3;
  B_.setZero();
  B_.block<3, 3>(0, 0) = 0.5 * dt * dt * I3;
  B_.block<3, 3>(3, 0) = dt * I3;
  // Base process noise (feet are added per cycle with their contact trust).
  Q_.setZero();
  Q_.block<3, 3>(0, 0) = p.process_position_noise * p.process_position_noise * dt * I3;
  Q_.block<3, 3>(3, 3) = p.process_velocity_noise * p.process_velocity_noise * dt * I3;
  // Measurement matrix (constant): rows 0-11 r_IF_i - r_IB, 12-23 v_B, 24-27 e_z^T r_IF_i.
  C_.setZero();
  for (int i = 0; i < 4; ++i) {
    C_.block<3, 3>(3 * i, 0) = -I3;
    C_.block<3, 3>(3 * i, 6 + 3 * i) = I3;
    C_.block<3, 3>(12 + 3 * i, 3) = I3;
    C_(24 + i, 6 + 3 * i + 2) = 1.0;
  }
  x_.setZero();
  P_.setIdentity();
}

void LinearKalmanFilter::Initialize(const Eigen::Vector3d& base_position, const Eigen::Vector3d& base_velocity,
                                    const std::array<Eigen::Vector3d, 4>& feet) {
  x_.segment<3>(0) = base_position;
  x_.segment<3>(3) = base_velocity;
  for (int i = 0; i < 4; ++i) x_.segment<3>(6 + 3 * i) = feet[i];
  const double sp = params_.initial_position_std * params_.initial_position_std;
  const double sv = params_.initial_velocity_std * params_.initial_velocity_std;
  P_.setZero();
  P_.diagonal().setConstant(sp);
  P_.diagonal().segment<3>(3).setConstant(sv);
  trust_ = {{1, 1, 1, 1}};
  updates_ = 0;
  initialized_ = true;
}

EstimatorStatus LinearKalmanFilter::InitializeFromKinematics(const KalmanInput& in, double base_x, double base_y) {
  if (!InputFinite(in) || !std::isfinite(base_x) || !std::isfinite(base_y)) return EstimatorStatus::kBadInput;
  // Base height: stance feet on the ground (all feet if none is in contact).
  double sum = 0.0;
  int n = 0;
  for (int i = 0; i < 4; ++i) {
    if (in.contact[i]) { sum += in.foot_relative_position[i].z(); ++n; }
  }
  if (n == 0) {
    for (int i = 0; i < 4; ++i) sum += in.foot_relative_position[i].z();
    n = 4;
  }
  const Eigen::Vector3d base(base_x, base_y, params_.ground_height - sum / n);
  std::array<Eigen::Vector3d, 4> feet;
  for (int i = 0; i < 4; ++i) feet[i] = base + in.foot_relative_position[i];
  Initialize(base, Eigen::Vector3d::Zero(), feet);
  for (int i = 0; i < 4; ++i) trust_[i] = in.contact[i] ? 1.0 : 0.0;
  return EstimatorStatus::kOk;
}

EstimatorStatus LinearKalmanFilter::Update(const KalmanInput& in, double dt) {
  if (!initialized_) return EstimatorStatus::kNotInitialized;
  if (!InputFinite(in) || !(dt > 0.0 && dt <= 1.0)) return EstimatorStatus::kBadInput;
  const KalmanParameters& p = params_;
  if (dt != A_(0, 3)) {  // process model for this dt (constant-acceleration discretization)
    A_.block<3, 3>(0, 3).diagonal().setConstant(dt);
    B_.block<3, 3>(0, 0).diagonal().setConstant(0.5 * dt * dt);
    B_.block<3, 3>(3, 0).diagonal().setConstant(dt);
    Q_.block<3, 3>(0, 0).diagonal().setConstant(p.process_position_noise * p.process_position_noise * dt);
    Q_.block<3, 3>(3, 3).diagonal().setConstant(p.process_velocity_noise * p.process_velocity_noise * dt);
  }

  // Contact trust: drops to 0 at lift-off, ramps linearly to 1 over contact_ramp_time after touch-down.
  std::array<double, 4> trust;
  for (int i = 0; i < 4; ++i) {
    if (!in.contact[i]) trust[i] = 0.0;
    else if (p.contact_ramp_time <= 0.0) trust[i] = 1.0;
    else trust[i] = std::min(1.0, trust_[i] + dt / p.contact_ramp_time);
  }

  // Predict: a = R_IB a_m + g (IMU specific force to world acceleration).
  const Eigen::Vector3d a = in.rotation * in.specific_force + Eigen::Vector3d(0.0, 0.0, -9.81);
  x_pred_.noalias() = A_ * x_;
  x_pred_.noalias() += B_ * a;
  for (int i = 0; i < 4; ++i) {  // rolling stance feet move with their sphere centre
    if (in.contact[i]) x_pred_.segment<3>(6 + 3 * i) += dt * in.foot_rolling_velocity[i];
  }
  P_pred_.noalias() = A_ * P_ * A_.transpose();
  P_pred_ += Q_;
  // The noise follows the ramp times the load trust; only the ramp is carried to the next update.
  std::array<double, 4> weight;
  for (int i = 0; i < 4; ++i) weight[i] = trust[i] * std::clamp(in.load_trust[i], 0.0, 1.0);
  const double qf = p.process_foot_noise * p.process_foot_noise * dt;
  for (int i = 0; i < 4; ++i) {
    const double scale = 1.0 + (1.0 - weight[i]) * p.swing_noise_scale;
    P_pred_.diagonal().segment<3>(6 + 3 * i).array() += qf * scale;
  }

  // Measurements and their noise (swing feet: velocity and height measurements de-weighted).
  const double rp = p.measurement_foot_position_noise * p.measurement_foot_position_noise;
  const double rv = p.measurement_foot_velocity_noise * p.measurement_foot_velocity_noise;
  const double rh = p.measurement_foot_height_noise * p.measurement_foot_height_noise;
  for (int i = 0; i < 4; ++i) {
    const double scale = 1.0 + (1.0 - weight[i]) * p.swing_noise_scale;
    y_.segment<3>(3 * i) = in.foot_relative_position[i];
    y_.segment<3>(12 + 3 * i) = in.foot_rolling_velocity[i] - in.foot_relative_velocity[i];
    y_(24 + i) = p.ground_height;
    r_diag_.segment<3>(3 * i).setConstant(rp);
    r_diag_.segment<3>(12 + 3 * i).setConstant(rv * scale);
    r_diag_(24 + i) = rh * scale;
  }

  if (p.velocity_outlier_gate > 0.0) {
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d e = y_.segment<3>(12 + 3 * i) - x_pred_.segment<3>(3);
      Eigen::Matrix3d S = P_pred_.block<3, 3>(3, 3);
      S.diagonal() += r_diag_.segment<3>(12 + 3 * i);
      const double d2 = e.dot(S.ldlt().solve(e));
      if (!(d2 > p.velocity_outlier_gate)) continue;  // (a NaN d^2 leaves the foot as it is)
      // A slipping foot: its velocity variance grows by d^2 / gate, and its position is held as if its trust were
      // gate / d^2 (the swing noise of the rest), so that the slip moves the foot, not the base.
      const double ratio = d2 / p.velocity_outlier_gate;
      r_diag_.segment<3>(12 + 3 * i) *= ratio;
      P_pred_.diagonal().segment<3>(6 + 3 * i).array() += qf * (1.0 - 1.0 / ratio) * p.swing_noise_scale;
    }
  }

  // Correct: K = P C^T (C P C^T + R)^-1, x = x + K (y - C x), P = (I - K C) P (symmetrized).
  innovation_.noalias() = y_ - C_ * x_pred_;
  PCt_.noalias() = P_pred_ * C_.transpose();
  S_.noalias() = C_ * PCt_;
  S_.diagonal() += r_diag_;
  Eigen::LLT<InnovationMatrix> llt(S_);
  if (llt.info() != Eigen::Success) return EstimatorStatus::kNumericalFailure;
  SinvCP_ = PCt_.transpose();
  llt.solveInPlace(SinvCP_);  // S^-1 C P
  K_ = SinvCP_.transpose();
  StateVector x_new = x_pred_;
  x_new.noalias() += K_ * innovation_;
  StateMatrix P_new = P_pred_;
  P_new.noalias() -= K_ * PCt_.transpose();
  P_new = 0.5 * (P_new + P_new.transpose()).eval();
  if (!x_new.allFinite() || !P_new.allFinite()) return EstimatorStatus::kNumericalFailure;
  x_ = x_new;
  P_ = P_new;
  trust_ = trust;
  ++updates_;
  return EstimatorStatus::kOk;
}

}  // namespace alma::estimator
