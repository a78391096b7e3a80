#pragma once
// Everything the contact-implicit planner needs at one time node (centroidal momentum (2.5)-(2.6), contact
// point kinematics for (2.9)-(2.14)), with exact analytic first derivatives with respect to q.
#include <string>
#include <vector>

#include "alma/model/data.hpp"

namespace alma::model {

/// Everything the contact-implicit planner needs at one time node, with first derivatives.
struct CentroidalKinematicsDerivatives {
  // inputs are q (nq) and v (nv); "dq" = derivative w.r.t. a tangent perturbation dq in R^nv of q:
  // q (+) dq = [r + dq_0:3, exp(dq_3:6) * R (world-frame rotation perturbation), q_j + dq_6:].
  Eigen::Matrix<double, 6, Eigen::Dynamic> A;        // 6 x nv, centroidal momentum matrix (2.6)
  Eigen::Matrix<double, 6, Eigen::Dynamic> dh_dq;    // 6 x nv, d(A(q) v)/dq at fixed v
  Eigen::Vector3d com;                               // CoM position in I
  Eigen::Matrix<double, 3, Eigen::Dynamic> dcom_dq;  // 3 x nv
  // per requested frame f (contact points): position, world-aligned linear velocity J_f v and derivatives
  std::vector<Eigen::Vector3d> frame_position;                                  // r_IF
  std::vector<Eigen::Matrix<double, 3, Eigen::Dynamic>> frame_jacobian;         // 3 x nv (= d r_IF/dq = d v_F/dv)
  std::vector<Eigen::Matrix<double, 3, Eigen::Dynamic>> frame_dvel_dq;          // 3 x nv d(J_f v)/dq at fixed v
  std::vector<Eigen::Matrix3d> frame_rotation;                                  // R_IF (EE orientation tracking)
  std::vector<Eigen::Matrix<double, 3, Eigen::Dynamic>> frame_angular_jacobian;  // 3 x nv
  // values-only extras (no extra cost): h = A v and the frames' linear velocities J_f v
  Eigen::Matrix<double, 6, 1> h = Eigen::Matrix<double, 6, 1>::Zero();  // centroidal momentum, 6
  std::vector<Eigen::Vector3d> frame_velocity;                          // J_f v, 3 each
};

/// Sized once for the model and the frame list; Compute() allocates nothing.
/// Derivatives are analytic: perturbing joint k by its tangent twist xi_k moves the subtree of k rigidly, so
/// d h_O / d q_k = xi_k x* Hc_k - Ic_k (xi_k x V_parent(k)) with Hc, Ic the subtree momentum and inertia.
class CentroidalKinematics {
 public:
  CentroidalKinematics(const Model& model, std::vector<std::string> frame_names);  // throws on unknown frame
  void Compute(const Eigen::VectorXd& q, const Eigen::VectorXd& v, CentroidalKinematicsDerivatives& out);
  CentroidalKinematicsDerivatives MakeOutput() const;
  const std::vector<std::string>& frame_names() const { return frame_names_; }
  const std::vector<int>& frame_indices() const { return frame_indices_; }

 private:
  const Model* model_;
  std::vector<std::string> frame_names_;
  std::vector<int> frame_indices_;
  Data<double> data_;
  std::vector<Vector6<double>> momentum_;   // subtree momenta Hc_i (about the origin)
};

}  // namespace alma::model
