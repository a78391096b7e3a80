#pragma once
// Whole-body controller formulation (thesis sec. 2.4, refs [20, 21]): a hierarchical QP over
// x = [vdot (nv); f (3 n_c)] (generalized accelerations, contact forces at the contact frames) that turns the
// planner's references into joint torques through the equations of motion  M vdot + b = S' tau + sum J_c' f_c.
//
//   priority 0: floating-base rows  M_b vdot - J_c,b' f = -b_b;  stance contacts  J_c vdot = -Jdot_c v;
//               free contacts  f_c = 0;  torque limits |M_j vdot + b_j - J_c,j' f| <= tau_max;
//               friction pyramids on stance contacts (4 faces, 0 <= f_z <= f_max, normal +z of I);
//               |f_c| <= f_max (box) on manipulation contacts.
//   priority 1: base pose (PD on the planned base pose/twist + planned acceleration), swing contacts
//               (PD on the planned position/velocity + planned acceleration), arm joints (PD on q*, qd*).
//   priority 2: planned contact forces, including the manipulation forces; regularisation of x.
//
// The torques  tau = M_j vdot + b_j - J_c,j' f  (the joint rows of the equations of motion) are the
// feed-forward term of the joint law (2.19)  tau = tau_ff + kp (q* - q) + kd (qd* - qd).
// Scaling: the QP works on y = f / f_s with f_s = m g / 4 and the EOM rows divided by m g, so that every block
// is O(1) and the regularisation does not bias the physics.
// Algorithm library: no DDS. Allocation-free after construction; Update() never throws.
#include "alma/model/data.hpp"
#include "alma/model/model.hpp"
#include "alma/wbc/hierarchical_qp.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace alma::wbc {

enum class ContactMode : int {
  Free = 0,          ///< no contact: zero force, tracked as a swing point if it is a foot
  Stance = 1,        ///< ground contact: no motion, friction pyramid
  Manipulation = 2,  ///< pushing an object: force tracked (no cone), no motion constraint
};

/// Indices into q_j of the arm joints (names starting with "ARM_"), in model order: the planner's v_a,prev order.
std::vector<int> ArmJoints(const model::Model& model);

struct WbcConfig {
  std::vector<std::string> contact_frames;  ///< empty: model::DefaultContactFrames (feet, EE, elbow)
  double friction_coefficient = 0.6;
  double max_normal_force = 1500.0;   ///< N, stance f_z upper bound
  double max_manipulation_force = 300.0;  ///< N, per component
  double torque_limit_scale = 1.0;    ///< tau_max = scale * URDF effort
  // Task gains (priority 1).
  double base_kp_lin = 400.0, base_kd_lin = 40.0, base_kp_ang = 400.0, base_kd_ang = 40.0;
  double swing_kp = 400.0, swing_kd = 40.0;
  double arm_kp = 400.0, arm_kd = 40.0;
  // Weights.
  double base_weight = 1.0, swing_weight = 1.0, arm_weight = 1.0;
  double force_weight = 1e-5;               ///< per N^2, ground contacts
  double manipulation_force_weight = 1e-1;  ///< per N^2: the planned arm force is tracked (almost) directly
  double regularization_weight = 1e-6;
  /// Largest accepted residual of the priority-0 equalities (EOM rows / (m g), stance accelerations in m/s^2):
  /// above it the solve counts as failed (the hierarchy could not satisfy the physics).
  double max_priority0_residual = 1e-4;
  // Output joint gains (2.19) per joint (n_j) and the damping used by the safe command.
  Eigen::VectorXd joint_kp;  ///< empty: 0 for all joints
  Eigen::VectorXd joint_kd;  ///< empty: 2 for all joints
  double damping_kd = 5.0;   ///< N m s / rad, safe command
  int max_consecutive_failures = 3;
  // Input sanity limits (values beyond are rejected).
  double max_base_speed = 10.0, max_joint_speed = 50.0, max_reference_force = 5000.0;
  double position_limit_margin = 0.2;  ///< rad beyond the URDF joint limits
  /// Priority-0 equalities (EOM rows, stance, free contacts) eliminated as constraints (exact, cheaper) instead of
  /// least-squares objectives of level 0 (Bellicoso et al.); both give the same answer when they are consistent.
  bool hard_priority0_equalities = true;
  HqpMode mode = HqpMode::Hierarchical;
  HqpSettings hqp;
};

/// The plan evaluated at the current time (thesis x*(t), u*(t)) with the contact schedule.
struct WbcReference {
  Eigen::Vector3d base_position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond base_orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d base_linear_velocity = Eigen::Vector3d::Zero();   ///< in I
  Eigen::Vector3d base_angular_velocity = Eigen::Vector3d::Zero();  ///< in I
  Eigen::Vector3d base_linear_acceleration = Eigen::Vector3d::Zero();
  Eigen::Vector3d base_angular_acceleration = Eigen::Vector3d::Zero();
  Eigen::VectorXd q_j, qd_j, qdd_j;        ///< n_j planned joint positions, velocities, accelerations
  std::vector<ContactMode> contact_mode;   ///< per contact frame
  Eigen::Matrix3Xd contact_position;       ///< 3 x n_c planned positions (used for Free feet)
  Eigen::Matrix3Xd contact_velocity;       ///< 3 x n_c
  Eigen::Matrix3Xd contact_acceleration;   ///< 3 x n_c
  Eigen::Matrix3Xd contact_force;          ///< 3 x n_c planned forces in I (f_g, f_m of (2.3))
  /// Sized for a controller (n_j joints, n_c contacts), all zero, every contact Free.
  static WbcReference Zero(int n_j, int n_c);
};

/// Joint command of the joint law (2.19); n_j each.
struct WbcCommand {
  Eigen::VectorXd tau_ff, q_des, qd_des, kp, kd;
};

/// Wall-clock timings of the last Update (microseconds).
struct WbcTiming {
  double model_us = 0.0;  ///< rigid-body algorithms and task assembly
  double qp_us = 0.0;     ///< hierarchical (or weighted) QP
  double total_us = 0.0;  ///< the whole Update
};

enum class WbcStatus {
  Ok,              ///< solved; command from this cycle
  HoldingLast,     ///< this solve failed; the last good command is held (fewer than max failures in a row)
  Fault,           ///< max failures in a row reached: damping command, latched until Reset()
  RejectedInput,   ///< non-finite or out-of-range state/reference: damping command this cycle
};
const char* ToString(WbcStatus status);

class WholeBodyController {
 public:
  /// Throws std::invalid_argument naming the item on a bad configuration (unknown frame, wrong gain sizes).
  WholeBodyController(const model::Model& model, const WbcConfig& config);

  /// One control cycle. q: nq, v: nv (docs/notation.md). Fills `command` (preallocated by Command()).
  /// Allocation-free, never throws.
  WbcStatus Update(const Eigen::VectorXd& q, const Eigen::VectorXd& v, const WbcReference& reference,
                   WbcCommand& command);
  /// A command sized for this controller (allocates; call once).
  WbcCommand MakeCommand() const;
  WbcReference MakeReference() const { return WbcReference::Zero(nj_, nc_); }
  void Reset();

  int num_contacts() const { return nc_; }
  int num_variables() const { return nx_; }
  const std::vector<std::string>& contact_frames() const { return contact_names_; }
  /// Last solution: x = [vdot; f] (nx), torques tau (n_j).
  const Eigen::VectorXd& solution() const { return x_; }
  const Eigen::VectorXd& torques() const { return tau_; }
  const HierarchicalQp& hqp() const { return hqp_; }
  const model::Data<double>& data() const { return data_; }
  /// Why the last Update was rejected ("" if it was not): a static string naming the field.
  const char* rejection_reason() const { return rejection_; }
  int consecutive_failures() const { return failures_; }
  const WbcTiming& timing() const { return timing_; }
  const WbcConfig& config() const { return config_; }

 private:
  bool CheckInput(const Eigen::VectorXd& q, const Eigen::VectorXd& v, const WbcReference& r);
  void BuildTasks(const Eigen::VectorXd& q, const Eigen::VectorXd& v, const WbcReference& r);
  void Damping(const Eigen::VectorXd& q, WbcCommand& command) const;

  const model::Model& model_;
  WbcConfig config_;
  model::Data<double> data_;
  std::vector<std::string> contact_names_;
  std::vector<int> arm_joints_;  ///< indices in q_j of the ARM_* joints
  int nq_, nv_, nj_, nc_, nx_;
  std::vector<int> contact_frames_;
  std::vector<bool> contact_is_foot_;
  int base_frame_ = 0;
  Eigen::VectorXd tau_max_, joint_kp_, joint_kd_;
  HierarchicalQp hqp_;
  int t_eom_, t_stance_, t_free_, t_torque_, t_friction_, t_manip_box_, t_base_, t_swing_, t_arm_, t_force_,
      t_manip_force_, t_reg_;
  double force_scale_ = 1.0;  ///< f_s (N)
  double eom_scale_ = 1.0;    ///< m g (N)
  // Workspace.
  std::vector<Eigen::Matrix<double, 6, Eigen::Dynamic>> Jc_;  ///< per contact 6 x nv
  Eigen::Matrix<double, 6, Eigen::Dynamic> Jb_;
  Eigen::Matrix3Xd bias_c_;
  Eigen::VectorXd x_, res_, tau_, last_tau_, last_q_des_, last_qd_des_;
  WbcTiming timing_;
  bool have_last_ = false;
  int failures_ = 0;
  bool fault_ = false;
  const char* rejection_ = "";
};

/// Hierarchical-QP task stack of the controller (names, priorities, capacities) for n contacts; exposed for
/// benchmarks and tests.
std::vector<HqpTaskSpec> WbcTaskSpecs(int nv, int nj, int nc, int n_arm, const WbcConfig& config);

}  // namespace alma::wbc
