#pragma once
/// What the robot's sensing says about one contact force f (on the robot, in I): A f = b in the least-squares
/// sense. For a frame on the arm A = J J^T and b = J tau_ext (J: the frame's 3 x 6 arm Jacobian, tau_ext = J^T f,
/// (2.3)), so directions that J^T does not see stay unobserved: ARM_ELBOW is moved by the two shoulder joints
/// only, and the minimum-norm force A^+ b there misses the part of a push along the elbow's unobserved direction.
/// An object that knows the force's direction (a door panel pushes along its normal, (2.12)) resolves that part
/// (ObjectEstimator::Step).
#include <Eigen/Core>

namespace alma::estimator {

struct ForceEquation {
  static constexpr int kJoints = 6;  ///< the arm's joints 12..17
  Eigen::Matrix<double, 3, kJoints> J = Eigen::Matrix<double, 3, kJoints>::Zero();  ///< tau = J^T f
  Eigen::Matrix<double, kJoints, 1> tau = Eigen::Matrix<double, kJoints, 1>::Zero();  ///< the arm's tau_ext
  bool valid = false;  ///< false: use the contact's force as given

  Eigen::Matrix3d A() const { return J * J.transpose(); }
  Eigen::Vector3d b() const { return J * tau; }
};

/// The force of `equation` that explains b best and has the smallest part off the unit direction `d`:
/// (A + eps (I - d d^T)) f = b with eps = 1e-6 trace(A). Where A sees every direction this is A^-1 b (eps is
/// negligible); a direction A does not see goes to d as far as it can. Zero if A is not finite or the system
/// stays singular (d in the unobserved plane). Fixed size: no allocation.
Eigen::Vector3d ResolveAlong(const ForceEquation& equation, const Eigen::Vector3d& d);

/// Several arm frames pushing at once share one tau_ext = sum_k J_k^T f_k (thesis fig. 3.12 (c): end-effector and
/// elbow together). A frame whose Jacobian sees all three force components (ARM_EE: smallest singular value of J
/// at least 5 % of the largest) keeps a free force; a frame that does not (ARM_ELBOW) pushes along its expected
/// direction, f_k = lambda_k d_k with lambda_k >= 0. The forces solve min |sum_k J_k^T f_k - tau|^2 with those
/// constraints (least squares with an active set on the lambdas; a frame whose push would be negative does not
/// push). Writes `forces` (count entries); false if count is out of [1, kMaxPushes] or the input is not finite.
/// Fixed size: no allocation.
constexpr int kMaxPushes = 4;
bool SharedArmForces(const ForceEquation* const* equations, const Eigen::Vector3d* directions, int count,
                     Eigen::Vector3d* forces);
/// Whether the frame's Jacobian sees every force direction (the rule of SharedArmForces).
bool SeesEveryDirection(const ForceEquation& equation);

}  // namespace alma::estimator
