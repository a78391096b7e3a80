#pragma once
/// Index layout of the planner's state and input vectors.
///   x = (h_com (6), q_b (6) = [r_IB, yaw, pitch, roll], q_j (n_a), x_o = per object [q_o (n_dof), v_o (n_dof)])  (2.2)
///       optionally followed by v_a,prev (n_pa): the arm joint velocities of the previous node, so that the cost can
///       price the arm's joint accelerations (v_a,k - v_a,k-1) / dt (PlannerConfig weights.arm_joint_acceleration)
///   u = (f_g (3 n_g), f_m (3 n_cio), v_j (n_a), p (2 n_cio))                                                     (2.3)
/// Manipulation pair k = l(i, j) = j * n_mp + i (0-based form of (2.18)) couples contact point i with object j.
#include <vector>

namespace alma::planner {

class Layout {
 public:
  Layout() = default;
  Layout(int num_joints, int num_feet, int num_manipulation_points, const std::vector<int>& object_dofs,
         int num_previous_arm_velocities = 0)
      : na_(num_joints), ng_(num_feet), nmp_(num_manipulation_points), npa_(num_previous_arm_velocities),
        object_dofs_(object_dofs) {
    int offset = kJoints + na_;
    for (int dof : object_dofs_) {
      object_offset_.push_back(offset);
      offset += 2 * dof;
    }
    previous_arm_velocity_ = offset;
    nx_ = offset + npa_;
    ncio_ = nmp_ * static_cast<int>(object_dofs_.size());
    nu_ = 3 * ng_ + 3 * ncio_ + na_ + 2 * ncio_;
  }

  static constexpr int kMomentum = 0;      ///< h_com: linear (0..2), angular (3..5)
  static constexpr int kBasePosition = 6;  ///< r_IB
  static constexpr int kBaseEuler = 9;     ///< yaw, pitch, roll (ZYX)
  static constexpr int kJoints = 12;       ///< q_j

  int nx() const { return nx_; }
  int nu() const { return nu_; }
  int NumJoints() const { return na_; }
  int NumFeet() const { return ng_; }
  int NumManipulationPoints() const { return nmp_; }
  int NumObjects() const { return static_cast<int>(object_dofs_.size()); }
  int NumPairs() const { return ncio_; }  ///< n_cio = n_mp * n_obj
  int ObjectDofs(int j) const { return object_dofs_[j]; }

  int ObjectPosition(int j) const { return object_offset_[j]; }
  int ObjectVelocity(int j) const { return object_offset_[j] + object_dofs_[j]; }
  /// v_a,prev: n_pa entries, one per arm joint in model order (0 when the planner does not price accelerations).
  int NumPreviousArmVelocities() const { return npa_; }
  int PreviousArmVelocity() const { return previous_arm_velocity_; }

  int Pair(int point, int object) const { return object * nmp_ + point; }  ///< l(i, j)
  int PairPoint(int k) const { return k % nmp_; }
  int PairObject(int k) const { return k / nmp_; }

  int GaitForce(int foot) const { return 3 * foot; }
  int ManipulationForce(int k) const { return 3 * ng_ + 3 * k; }
  int JointVelocity() const { return 3 * ng_ + 3 * ncio_; }
  int Slack(int k) const { return 3 * ng_ + 3 * ncio_ + na_ + 2 * k; }  ///< p_k1, p_k2

 private:
  int na_ = 0, ng_ = 0, nmp_ = 0, npa_ = 0, ncio_ = 0, nx_ = 0, nu_ = 0, previous_arm_velocity_ = 0;
  std::vector<int> object_dofs_, object_offset_;
};

}  // namespace alma::planner
