#pragma once
// Static joint torques of a set of revolute joints (the torque rows of the planner's (2.10)) with exact, analytical
// first derivatives. The torque that holds joint i still against gravity and point forces on its subtree D(i) is
//   tau_i = -z_i . M_i,   M_i = sum_{b in D(i)} (c_b - p_i) x m_b g  +  sum_{c in D(i)} (r_c - p_i) x f_c
// (z_i, p_i: joint axis and origin in I; c_b, m_b: body CoMs and masses; f_c on the robot at r_c), i.e.
// tau = g(q) - sum_c J_c^T f_c restricted to those joints. A rotation w about an axis through a point of the chain
// proximal to i turns every lever d and z_i, so d tau_i = -(w x z_i) . M_i - z_i . sum (w x d) x F; a joint j
// inside D(i) turns only D(j): d tau_i = -z_i . sum_{D(j)} (z_j x (x - p_j)) x F.
#include <vector>

#include "alma/model/data.hpp"

namespace alma::model {

class StaticTorques {
 public:
  /// joints_v: velocity indices of revolute joints (e.g. the arm's). max_forces: point forces per Compute.
  StaticTorques(const Model& model, std::vector<int> joints_v, int max_forces);
  /// frames: model frame index of each force, forces: 3 x n (n <= max_forces, world-aligned, on the robot).
  /// Fills tau (n_joints), dtau_dq (n_joints x nv, tangent dq as in Integrate) and dtau_df (n_joints x 3n_max).
  /// Runs ForwardKinematics(q) on its own Data. Allocation-free.
  void Compute(const Eigen::VectorXd& q, const int* frames, const Eigen::Matrix3Xd& forces);

  Eigen::VectorXd tau;
  Eigen::MatrixXd dtau_dq;
  Eigen::MatrixXd dtau_df;

 private:
  bool InSubtree(int body, int root) const { return subtree_[root * nb_ + body] != 0; }  ///< root or a descendant
  const Model* model_;
  Data<double> data_;
  int nb_ = 0;
  std::vector<char> subtree_;              ///< nb x nb: subtree_[root * nb + body]
  std::vector<int> joint_body_;            ///< body index of each joint
  std::vector<Eigen::Vector3d> com_;       ///< world CoM per body
  std::vector<Eigen::Vector3d> gravity_;   ///< m_b g per body
};

}  // namespace alma::model
