#pragma once
/// The contact-implicit optimal control problem (2.1) of the whole-body planner, for the SLQ solver.
///
/// State and input (2.2), (2.3): see layout.hpp. Continuous dynamics, integrated with explicit Euler over dt:
///   h_com_dot = [m g + sum f_g + sum f_m ; sum r_com,i x f_g,i + sum r_com,k x f_m,k]       (2.5)
///   q_b_dot   = [v_B ; T(e)^{-1} omega_B],  [v_B; omega_B] = A_b^{-1} (h_com - A_j v_j)      (2.6)
///   q_j_dot   = v_j                                                                          (2.7)
///   x_o,j_dot = [v_o,j ; M_o,j^{-1} (-sum_i J_o_i,j^T f_m,l(i,j) - b_o,j)]                   (2.18)
/// Equalities (projected): gait (2.9) stance no-slip v_i = 0, swing v_i . n = v*(t) and f_g,i = 0;
/// relaxed complementarity (2.11) phi_k lambda_k = p_k1, phidot_k lambda_k = p_k2 for every pair k
/// (or, in the multi-phase baseline, a prescribed closed/open schedule).
/// Inequalities (relaxed barrier / AL in the solver): friction cone (2.9), phi_k >= 0 and lambda_k >= 0 for
/// geometric objects (2.11), arm joint velocity limits (2.10), door-frame constraint (2.10), joint position limits.
/// Cost (2.4): alpha1 EE pose tracking, alpha2 robot state tracking, alpha3 object tracking, input regularisation
/// including the slack penalty; the terminal cost repeats the state terms scaled.
#include "alma/ocp_solver/problem.hpp"
#include "alma/planner/layout.hpp"
#include "alma/planner/planner_config.hpp"

#include <Eigen/Geometry>

#include <memory>
#include <vector>

namespace alma::model {
class Model;
}

namespace alma::planner {

/// Run-time task reference (TaskReference message): cost modes and targets; switchable between solves.
struct TaskTargets {
  std::array<double, 3> alpha{0.0, 1.0, 1.0};
  Eigen::Vector3d base_position{0, 0, 0.55};
  Eigen::Vector3d base_euler_zyx{0, 0, 0};
  /// Base reference trajectory: from base_start (x, y) at base_start_time towards base_position at base_speed
  /// [m/s] horizontally (0: base_position at all times); z is base_position's.
  double base_speed = 0.0;
  Eigen::Vector3d base_start{0, 0, 0};
  double base_start_time = 0.0;
  /// The base position reference at time t, and its velocity (the linear momentum reference is m times it).
  Eigen::Vector3d BaseReference(double t) const;
  Eigen::Vector3d BaseVelocityReference(double t) const;
  Eigen::Vector3d ee_position{0.8, 0, 0.6};
  Eigen::Matrix3d ee_rotation = Eigen::Matrix3d::Identity();
  std::vector<Eigen::VectorXd> object_position, object_velocity;  ///< per object, n_dof each (the targets)
  /// Object reference trajectories: object j's reference moves from object_start[j] at object_start_time[j]
  /// towards object_position[j] at object_speed[j] (0: object_position[j] at all times).
  std::vector<Eigen::VectorXd> object_start;
  std::vector<double> object_speed, object_start_time;
  std::vector<double> object_settle_time;  ///< > 0: the ramp ends in an exponential approach (ObjectConfig)
  /// DoF i of object j's position reference at time t, and its velocity reference (object_velocity once the ramp
  /// has arrived). Allocation-free.
  double ObjectReference(int j, int i, double t) const;
  double ObjectVelocityReference(int j, int i, double t) const;
};

/// Per-node mode information (also published in MpcPlan): stance feet and, in the multi-phase baseline, whether
/// each manipulation pair is prescribed closed.
struct NodeModes {
  StanceFlags stance{true, true, true, true};
  std::vector<bool> pair_closed;  ///< multi-phase baseline only
};

/// The arm joints of a model: indices into q_j of the joints named ARM_*, in model order.
std::vector<int> ArmJointIndices(const model::Model& model);
/// Entries v_a,prev of the planner's state for this config (layout.hpp): the arm joint count when the cost prices
/// arm joint accelerations (weights.arm_joint_acceleration > 0), else 0. The WBC's plan adapter needs the same.
int PreviousArmVelocityCount(const model::Model& model, const PlannerConfig& config);

class ContactImplicitProblem final : public ocp::Problem {
 public:
  /// Builds the problem from config; throws std::invalid_argument naming the bad entry (unknown frame, object
  /// without mass, inconsistent dimensions). `workers` = number of solver threads.
  ContactImplicitProblem(std::shared_ptr<const model::Model> model, PlannerConfig config, int workers = 1);
  ~ContactImplicitProblem() override;

  ocp::ProblemDimensions Dimensions() const override;
  void PrepareSolve(double t0) override;
  bool EvaluateStage(int k, const Eigen::VectorXd& x, const Eigen::VectorXd& u, int worker,
                     ocp::StageValues& out) override;
  bool LinearizeStage(int k, const Eigen::VectorXd& x, const Eigen::VectorXd& u, int worker,
                      ocp::StageApproximation& out) override;
  bool EvaluateTerminal(const Eigen::VectorXd& x, int worker, ocp::TerminalValues& out) override;
  bool LinearizeTerminal(const Eigen::VectorXd& x, int worker, ocp::TerminalApproximation& out) override;

  const Layout& layout() const { return layout_; }
  const PlannerConfig& config() const { return config_; }
  const model::Model& robot() const { return *model_; }
  const ObjectModel& object(int j) const { return *objects_[j]; }

  /// Targets and task modes (2.4), effective from the next Solve().
  void SetTargets(const TaskTargets& targets);
  const TaskTargets& targets() const { return targets_; }
  void SetGait(const Gait& gait);
  const Gait& gait() const { return gait_; }
  /// Start time of the problem (set by PrepareSolve).
  double StartTime() const { return t0_; }
  NodeModes ModesAt(double t) const;
  /// The gait's stance flags at t (allocation-free part of ModesAt).
  StanceFlags Stance(double t) const;

  /// Planner state from a measured robot state (RobotState): base pose (r_IB, quaternion of R_IB), world-aligned
  /// base twist, joints, and the objects' generalized positions/velocities (ObjectState); h_com = A(q) v (2.6).
  /// Throws std::invalid_argument on wrong sizes.
  Eigen::VectorXd StateFromMeasurement(const Eigen::Vector3d& base_position, const Eigen::Quaterniond& base_orientation,
                                       const Eigen::Vector3d& base_linear_velocity,
                                       const Eigen::Vector3d& base_angular_velocity, const Eigen::VectorXd& q_joints,
                                       const Eigen::VectorXd& qd_joints,
                                       const std::vector<Eigen::VectorXd>& object_positions,
                                       const std::vector<Eigen::VectorXd>& object_velocities) const;

  /// Initial state from config (robot pose, nominal joints, object initial states, zero momentum).
  Eigen::VectorXd InitialState() const;
  /// Static input guess: weight shared among stance feet, zero manipulation forces, joint velocities and slacks.
  Eigen::VectorXd StaticInput(double t) const;

  /// Diagnostics of one node for plots and tests: gap, normal force, slacks per pair, EE position.
  struct PairDiagnostics {
    double gap = 0, gap_rate = 0, normal_force = 0, slack1 = 0, slack2 = 0, complementarity = 0;
    Eigen::Vector3d contact_position = Eigen::Vector3d::Zero(), force = Eigen::Vector3d::Zero();
    Eigen::Vector3d frame_coordinates = Eigen::Vector3d::Zero();
  };
  void Diagnose(const Eigen::VectorXd& x, const Eigen::VectorXd& u, std::vector<PairDiagnostics>& pairs) const;
  /// Contact modes known from the measured state x before a solve: marks balls released for good (release_gap)
  /// and records which pairs are open at the first node (constraints.open_contact_gap). Allocation-free.
  void ObserveMeasuredState(const Eigen::VectorXd& x);
  /// Zeroes the manipulation forces and slacks of the pairs known to be open at node k (see ObserveMeasuredState),
  /// so that a warm start already satisfies that node's exact (2.11). Returns true if u changed.
  bool ZeroKnownOpenContacts(int k, Eigen::VectorXd& u) const;
  /// Whether pair `pair` is known open at node k: (2.11) then holds exactly there, f_m = 0, p = 0.
  bool KnownOpen(int k, int pair) const;
  /// World position of a frame at state x (for plots and metrics).
  Eigen::Vector3d FramePosition(const Eigen::VectorXd& x, const std::string& frame) const;
  /// Indices into q_j of the arm joints (model order); v_a,prev of the layout follows this order.
  const std::vector<int>& ArmJoints() const { return arm_joints_; }
  /// Sets x's previous arm joint velocities v_a,prev (if the layout has them) to those of the input u.
  void SetPreviousArmVelocities(const Eigen::VectorXd& u, Eigen::VectorXd& x) const;
  /// Continuous-time flow map f(x, u) at time t (used by the planner-model plant of `alma plan`; its v_a,prev rate
  /// is (v_a - v_a,prev) / dt, the Euler form of x_next = v_a: a plant sets v_a,prev itself).
  bool Flow(double t, const Eigen::VectorXd& x, const Eigen::VectorXd& u, Eigen::VectorXd& xdot) const;

 private:
  struct Workspace;
  /// Robot kinematics at state x with joint velocities vj: q, base twist from (2.6), frame positions and
  /// velocities, CoM, and (if derivatives) their Jacobians w.r.t. x and u, stored in ws.
  bool RobotKinematics(const Eigen::VectorXd& x, const Eigen::Ref<const Eigen::VectorXd>& vj, Workspace& ws,
                       bool derivatives) const;
  bool Evaluate(double t, const Eigen::VectorXd& x, const Eigen::VectorXd& u, Workspace& ws, bool derivatives,
                ocp::StageValues& values, ocp::StageApproximation* approx, bool initial_node) const;
  void AddCost(double t, const Eigen::VectorXd& x, const Eigen::VectorXd& u, Workspace& ws, bool derivatives,
               double scale, bool state_terms_only, double& cost, Eigen::VectorXd* q, Eigen::VectorXd* r,
               Eigen::MatrixXd* Q, Eigen::MatrixXd* R) const;

  double ManipulationRadius(int point) const {
    return config_.manipulation_radii.empty() ? 0.0 : config_.manipulation_radii[point];
  }
  /// Slack penalty of a point-mass pair as the residuals r_eo f^T, rdot_eo f^T (see the .cpp).
  void AddPointMassContactCost(int pair, const Eigen::VectorXd& x, const Eigen::VectorXd& u, Workspace& ws,
                               bool derivatives, double scale, double& cost, ocp::StageApproximation* approx) const;
  void AddBallLandingCost(int object, const Eigen::VectorXd& x, double weight, bool derivatives, double& cost,
                          Eigen::VectorXd* gq, Eigen::MatrixXd* Hq) const;

  std::shared_ptr<const model::Model> model_;
  PlannerConfig config_;
  Layout layout_;
  std::vector<std::unique_ptr<ObjectModel>> objects_;
  Gait gait_;
  TaskTargets targets_;
  double t0_ = 0.0;
  std::vector<char> open_at_first_node_;  ///< per pair, from ObserveMeasuredState
  std::vector<char> released_;            ///< per object: a ball thrown for good
  int nodes_ = 0;
  int max_equalities_ = 0, max_inequalities_ = 0;
  // Frames evaluated by the kinematics: feet, manipulation points, end-effector (unique list).
  std::vector<std::string> frames_;
  std::vector<int> foot_frame_, manipulation_frame_;
  int ee_frame_ = 0;
  std::vector<int> arm_joints_;  ///< indices into q_j of the arm joints (velocity limits)
  std::vector<int> joint_leg_;   ///< per joint: leg index (LF, RF, LH, RH) or -1
  Eigen::VectorXd joint_lower_, joint_upper_, joint_velocity_limit_;
  Eigen::VectorXd nominal_joints_;
  double mass_ = 0.0;
  mutable std::vector<std::unique_ptr<Workspace>> workspaces_;  // one per worker + one for diagnostics
};

}  // namespace alma::planner
