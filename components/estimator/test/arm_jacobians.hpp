#pragma once
// Synthetic arm-frame Jacobians (3 x 6, tau = J^T f) shared by the estimator tests: an end-effector whose joints see
// every force direction, and an elbow moved by the two shoulder joints only (SH_ROT: z x r, SH_FLE: y x r, for
// the folded arm of door_push_elbow).
#include <Eigen/Core>

namespace alma::estimator::test_jacobians {

inline Eigen::Matrix<double, 3, 6> EndEffector() {
  Eigen::Matrix<double, 3, 6> J;
  J << 0.0, 0.55, 0.3, 0.0, 0.1, 0.0,  //
      0.5, 0.0, 0.0, 0.2, 0.0, 0.05,   //
      0.1, -0.2, 0.4, 0.3, 0.0, 0.1;
  return J;
}

inline Eigen::Matrix<double, 3, 6> Elbow() {
  Eigen::Matrix<double, 3, 6> J = Eigen::Matrix<double, 3, 6>::Zero();
  J.col(0) << 0.0, 0.32, 0.0;
  J.col(1) << 0.31, 0.0, -0.32;
  return J;
}

}  // namespace alma::estimator::test_jacobians
