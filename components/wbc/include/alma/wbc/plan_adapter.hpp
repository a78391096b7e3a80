#pragma once
// Evaluation of the planner's solution (thesis sec. 2.4: x*(t), u*(t), mode schedule, optional feedback gains)
// at the controller's time into a WbcReference. DDS-free: the plan is read through PlanView (pointers into the
// received MpcPlan message, see wbc_component.hpp).
//
// Planner layout (components/planner/include/alma/planner/layout.hpp, (2.2), (2.3), (2.16)):
//   x = (h_com (6), q_b (6) = [r_IB, yaw, pitch, roll], q_j (n_a), x_o per object [q_o (n_dof), v_o (n_dof)])
//   u = (f_g (3 n_g), f_m (3 n_cio), v_j (n_a), p (2 n_cio)),  pair k = l(i, j) = j n_mp + i  (2.18)
//
// Evaluation at time t (s = t - t0, k = floor(s / dt), a = s / dt - k):
//   x*(t) = (1 - a) x_k + a x_{k+1}                       (linear interpolation of the planned state)
//   u*(t) = u_k + K_k (x_meas - x*(t))                    (zero-order hold, feedback only for k < gain_nodes)
//   base pose from q_b (ZYX Euler -> quaternion); base twist from the difference of consecutive planned base
//   poses: v_B = (r_{k+1} - r_k) / dt, omega_B = T(e(t)) (e_{k+1} - e_k) / dt (euler.hpp); qd_j = v_j of u*(t);
//   planned accelerations zero (the plan is piecewise linear); stance from foot_contact bits of node k,
//   manipulation contacts from manip_contact bits with the force f_m of each active pair on its frame (the forces
//   of the pairs that share a frame add up); swing-foot positions/velocities from forward kinematics of the
//   planned configuration q*(t), v*(t).
// Everything is allocation-free after construction and never throws outside the constructor.
#include "alma/model/data.hpp"
#include "alma/model/model.hpp"
#include "alma/wbc/whole_body_controller.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace alma::wbc {

/// A received plan (fields of alma::msg::MpcPlan); the pointers must stay valid while it is used.
struct PlanView {
  uint64_t t0_ns = 0;  ///< time of node 0
  double dt = 0.0;     ///< node spacing, s
  int nodes = 0, nx = 0, nu = 0;
  const double* x = nullptr;  ///< nodes x nx row-major
  size_t x_size = 0;
  const double* u = nullptr;  ///< nodes x nu row-major
  size_t u_size = 0;
  const uint8_t* foot_contact = nullptr;  ///< per node, bit i = foot i (LF RF LH RH) in stance
  size_t foot_contact_size = 0;
  const uint8_t* manip_contact = nullptr;  ///< per node, bit k = manipulation pair k active
  size_t manip_contact_size = 0;
  bool has_gains = false;
  int gain_nodes = 0;
  const double* gains = nullptr;  ///< gain_nodes x (nu x nx row-major)
  size_t gains_size = 0;
  int solver_status = 0;  ///< planner's status; negative = failed solve (the plan is the last good one)
};

struct PlanAdapterConfig {
  int num_joints = 18;  ///< n_a
  std::vector<std::string> foot_frames{"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"};  ///< n_g, bit order of foot_contact
  /// The planner's manipulation contact points (PlannerConfig::manipulation_frames, n_mp), in its order.
  std::vector<std::string> manipulation_frames{"ARM_EE"};
  /// Degrees of freedom of each planner object (n_obj entries; pairs n_cio = n_mp n_obj).
  std::vector<int> object_dofs;
  /// Entries v_a,prev at the end of the plan's state (the planner's arm joint count when it prices arm joint
  /// accelerations, PlannerConfig weights.arm_joint_acceleration; else 0). Fixes nx with object_dofs.
  int previous_arm_velocities = 0;
  bool use_feedback = true;        ///< apply K_k when the plan has gains and a measured state is given
  /// Base acceleration feed-forward from the planned momentum rate (2.5): A_b(q*) vdot_b* = hdot*(x*, u*), joint
  /// accelerations at their (zero) references, Adot v neglected. Without it the base task only has the PD about
  /// x*(t), which re-starts at the measured state with every plan, and the planned forces lose their effect.
  bool acceleration_feedforward = true;
  /// Joint references as a first-order hold of the planned joint velocities (inputs of (2.3)), with their
  /// acceleration fed forward, instead of the zero-order hold with zero acceleration: qd_j*(t) linear from v_j,k-1
  /// at t_k to v_j,k at t_k+1, qdd_j* = (v_j,k - v_j,k-1) / dt (v_j,-1: the plan's v_a,prev for the arm joints,
  /// v_j,0 for the others). The planner pairs v_j,k with the state at the end of node k's step, so the arm's
  /// velocity at each node is the one the plan predicts there. The planner's arm is kinematic (joint velocities
  /// jump between nodes); a real arm follows them only if its acceleration is fed forward (ball throw,
  /// docs/wbc.md, docs/scenarios.md). Off by default.
  bool joint_acceleration_feedforward = false;
  double max_lead_s = 0.05;        ///< t may precede t0 by this much (clock jitter); more: FutureStamp
  double max_age_s = 0.5;          ///< t - t0 above this: Stale (also beyond the horizon)
};

enum class PlanStatus {
  Ok,
  NoPlan,            ///< nothing validated yet
  BadDimensions,     ///< nx/nu/nodes/sizes inconsistent with the configured layout
  NonFinite,         ///< NaN/inf in x, u, dt or gains
  FutureStamp,       ///< t < t0 - max_lead_s (clock mismatch)
  Stale,             ///< t beyond the horizon or older than max_age_s
};
const char* ToString(PlanStatus status);

class PlanAdapter {
 public:
  /// wbc_contact_frames: the controller's contacts (WholeBodyController::contact_frames()). Throws
  /// std::invalid_argument naming the frame when a foot or manipulation frame is not a WBC contact.
  PlanAdapter(const model::Model& model, const PlanAdapterConfig& config,
              const std::vector<std::string>& wbc_contact_frames);

  int expected_nx() const { return nx_; }
  int expected_nu() const { return nu_; }
  int num_pairs() const { return ncio_; }
  /// WBC contact index of manipulation pair k (n_cio).
  int PairContact(int k) const { return pair_contact_[k]; }

  /// Full check of a newly received plan (dimensions against the layout, sizes, finite values everywhere,
  /// solver_status ignored). O(nodes (nx + nu) + gain_nodes nu nx): call once per new plan, not every cycle.
  PlanStatus Validate(const PlanView& plan);
  /// Why the last Validate/Evaluate failed: a static string naming the field ("" when ok).
  const char* reason() const { return reason_; }

  /// The planner state (2.2) of a measured robot: h_com = A(q) v (2.6), q_b = [r_IB, ZYX(R_IB)], q_j; the object
  /// states are copied from `x_plan` (the WBC has no object estimate, so they contribute no feedback).
  /// q: nq, v: nv, x_plan, x_out: nx.
  void MeasuredState(const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Eigen::VectorXd& x_plan,
                     Eigen::VectorXd& x_out);

  /// Evaluates a validated plan at t_ns into `ref` (sized by WholeBodyController::MakeReference()). q, v: the
  /// measured robot (nq, nv) for the feedback term; pass nullptr to skip it. Returns FutureStamp/Stale when t is
  /// outside [t0 - max_lead, min(t0 + (nodes - 1) dt, t0 + max_age)], NonFinite if the result is not finite.
  PlanStatus Evaluate(const PlanView& plan, uint64_t t_ns, const Eigen::VectorXd* q, const Eigen::VectorXd* v,
                      WbcReference& ref);

  /// Last evaluation: interpolated state x*(t) (nx), input u*(t) with feedback (nu), node index k and fraction a.
  const Eigen::VectorXd& state() const { return x_; }
  const Eigen::VectorXd& input() const { return u_; }
  int node() const { return k_; }
  double fraction() const { return a_; }

 private:
  PlanStatus Fail(PlanStatus status, const char* why) {
    reason_ = why;
    return status;
  }

  const model::Model& model_;
  PlanAdapterConfig config_;
  model::Data<double> data_;
  int nj_, ng_, nmp_, nobj_, ncio_, nx_, nu_, nc_;
  std::vector<int> foot_contact_;   ///< WBC contact index of each foot
  std::vector<int> pair_contact_;   ///< WBC contact index of each pair
  std::vector<int> contact_frame_;  ///< model frame of each WBC contact
  Eigen::VectorXd x_, x_next_, u_, x_meas_, dx_, q_plan_, v_plan_, start_velocity_;  ///< last: the joint velocities the hold starts node k from
  std::vector<int> arm_joints_;  ///< indices into q_j of the arm joints, the order of the plan's v_a,prev
  int k_ = 0;
  double a_ = 0.0;
  const char* reason_ = "no plan";
};

}  // namespace alma::wbc
