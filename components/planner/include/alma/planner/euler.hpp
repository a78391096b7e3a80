#pragma once
/// ZYX Euler angles e = (yaw, pitch, roll) of the planner's base pose q_b (docs/notation.md):
/// R_IB = Rz(yaw) Ry(pitch) Rx(roll), world angular velocity omega = T(e) e_dot.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>

namespace alma::planner {

template <typename S>
Eigen::Matrix<S, 3, 3> RotationZyx(const Eigen::Matrix<S, 3, 1>& e) {
  using std::cos;
  using std::sin;
  const S cy = cos(e[0]), sy = sin(e[0]), cp = cos(e[1]), sp = sin(e[1]), cr = cos(e[2]), sr = sin(e[2]);
  Eigen::Matrix<S, 3, 3> R;
  R << cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,  //
      sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,   //
      -sp, cp * sr, cp * cr;
  return R;
}

/// T(e): omega = T(e) e_dot (columns z, Rz y, Rz Ry x).
template <typename S>
Eigen::Matrix<S, 3, 3> EulerRateToOmega(const Eigen::Matrix<S, 3, 1>& e) {
  using std::cos;
  using std::sin;
  const S cy = cos(e[0]), sy = sin(e[0]), cp = cos(e[1]), sp = sin(e[1]);
  Eigen::Matrix<S, 3, 3> T;
  T << S(0), -sy, cy * cp,  //
      S(0), cy, sy * cp,    //
      S(1), S(0), -sp;
  return T;
}

/// e_dot = T(e)^{-1} omega (singular at pitch = +-pi/2).
template <typename S>
Eigen::Matrix<S, 3, 1> OmegaToEulerRate(const Eigen::Matrix<S, 3, 1>& e, const Eigen::Matrix<S, 3, 1>& w) {
  using std::cos;
  using std::sin;
  const S cy = cos(e[0]), sy = sin(e[0]), cp = cos(e[1]), sp = sin(e[1]);
  const S a = w[0] * cy + w[1] * sy;
  return Eigen::Matrix<S, 3, 1>(a * sp / cp + w[2], -w[0] * sy + w[1] * cy, a / cp);
}

/// d(T(e)^{-1} omega)/de at fixed omega (3 x 3), analytic.
inline Eigen::Matrix3d OmegaToEulerRateDerivative(const Eigen::Vector3d& e, const Eigen::Vector3d& w) {
  const double cy = std::cos(e[0]), sy = std::sin(e[0]), cp = std::cos(e[1]), sp = std::sin(e[1]);
  const double a = w[0] * cy + w[1] * sy;
  const double da_dy = -w[0] * sy + w[1] * cy;
  Eigen::Matrix3d D = Eigen::Matrix3d::Zero();
  D(0, 0) = da_dy * sp / cp;
  D(0, 1) = a / (cp * cp);
  D(1, 0) = -w[0] * cy - w[1] * sy;
  D(2, 0) = da_dy / cp;
  D(2, 1) = a * sp / (cp * cp);
  return D;
}

inline Eigen::Matrix3d Skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d S;
  S << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
  return S;
}

/// Rotation vector zeta = log(R) and the inverse of the left Jacobian of SO(3), J_l^{-1}(zeta), so that
/// d zeta = J_l^{-1}(zeta) d theta for R -> exp(d theta) R.
inline Eigen::Vector3d LogSo3(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}
inline Eigen::Matrix3d LeftJacobianInverseSo3(const Eigen::Vector3d& zeta) {
  const double th = zeta.norm();
  const Eigen::Matrix3d W = Skew(zeta);
  if (th < 1e-6) return Eigen::Matrix3d::Identity() - 0.5 * W + W * W / 12.0;
  const double c = (1.0 / (th * th)) * (1.0 - th * std::sin(th) / (2.0 * (1.0 - std::cos(th))));
  return Eigen::Matrix3d::Identity() - 0.5 * W + c * W * W;
}

}  // namespace alma::planner
