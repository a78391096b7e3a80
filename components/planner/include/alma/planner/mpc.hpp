#pragma once
/// Receding-horizon MPC around the SLQ solver (thesis 2.4): T = 1 s horizon re-planned at >= 60 Hz, warm
/// started from the shifted previous solution, a fixed number of iterations per cycle (real-time iteration).
/// The plan can be evaluated at any time (state, input with its feedback gain, mode schedule).
#include "alma/ocp_solver/slq_solver.hpp"
#include "alma/planner/contact_implicit_problem.hpp"

#include <memory>
#include <vector>

namespace alma::planner {

/// An optimal plan: time-stamped state and input trajectories, affine feedback gains and the mode schedule.
struct Plan {
  double t0 = 0.0, dt = 0.0;
  std::vector<Eigen::VectorXd> x;  ///< N + 1 states
  std::vector<Eigen::VectorXd> u;  ///< N inputs
  std::vector<Eigen::MatrixXd> K;  ///< N gains (nu x nx), u = u_k + K_k (x - x_k)
  std::vector<NodeModes> modes;    ///< N + 1 nodes
  bool valid = false;
  int Nodes() const { return static_cast<int>(u.size()); }
  /// Input at time t for the measured state x: zero-order hold of node k = floor((t - t0) / dt) with its
  /// feedback law about the planned state at t, u_k + K_k (x - x*(t)), x*(t) linear between x_k and x_k+1;
  /// clamped to the horizon. Writes into `u_out` (pre-sized, no allocation).
  void Input(double t, const Eigen::VectorXd& x_measured, Eigen::VectorXd& u_out) const;
  /// State reference at time t (linear interpolation).
  void State(double t, Eigen::VectorXd& x_out) const;
};

/// The grasp release of a held object (a ball with attached_to) read from a plan: true when no contact point of
/// `layout` puts a force above `force_threshold` [N] on object j at any node of the plan, i.e. the plan lets go of
/// it now and does not take it back within its horizon. Contact-implicit: the release the relaxed complementarity
/// (2.11), (2.14) chose; multi-phase baseline: the first plan at or after switch_time (f_m = 0 by the schedule).
/// The planner component publishes it as the Grasp command (docs/scenarios.md, "Ball throw"). Allocation-free.
bool PlanReleasesObject(const Plan& plan, const Layout& layout, int object, double force_threshold = 1.0);

struct MpcSettings {
  int iterations_per_update = 1;  ///< real-time iteration count per cycle
  int initial_iterations = 30;    ///< first (cold) solve
  /// After this many updates in a row whose line search failed (the real-time iteration kept the shifted plan:
  /// every rollout from the measured state diverged), the next update restarts like the first one (hold the
  /// state, static inputs, `restart_iterations` iterations). 0: never. Without it a plan that the robot no longer
  /// follows stays stale: seen on the full stack, 89-259 failed updates in a row until the door was lost.
  int restart_after_failed_line_searches = 3;
  int restart_iterations = 10;
  int threads = 1;
  ocp::SolverSettings solver;     ///< remaining solver settings
};

struct MpcStatistics {
  int updates = 0, failures = 0;
  int restarts = 0;  ///< re-initialisations after failed line searches (MpcSettings)
  std::vector<double> solve_ms;  ///< per update
  ocp::SolveStatus last_status = ocp::SolveStatus::kInvalidInput;
};

class Mpc {
 public:
  Mpc(std::shared_ptr<ContactImplicitProblem> problem, MpcSettings settings);
  ~Mpc();
  /// Re-plans from state x at time t (shift + warm start + RTI). On failure (solver status, non-finite values, or
  /// a cost more than 20x the last good plan's, at most 3 updates in a row) keeps the last good plan, warm starts
  /// the next update from it, and returns false.
  bool Update(double t, const Eigen::VectorXd& x);
  const Plan& plan() const { return plan_; }
  const ocp::SolveResult& LastResult() const;
  const MpcStatistics& statistics() const { return stats_; }
  ContactImplicitProblem& problem() { return *problem_; }
  ocp::SlqSolver& solver() { return *solver_; }

 private:
  std::shared_ptr<ContactImplicitProblem> problem_;
  MpcSettings settings_;
  std::unique_ptr<ocp::SlqSolver> solver_;
  Plan plan_;
  MpcStatistics stats_;
  /// After a failed update: warm start the solver from the last good plan shifted to t.
  void RestoreWarmStart(double t);
  /// After a shift by `shift` stages of a solution that started at source_t0: re-seed the ground forces of every
  /// stage whose stance differs from that of the stage its input came from.
  void RepairShiftedStages(double source_t0, int shift);
  static constexpr double kCostJump = 20.0, kCostFloor = 1e2;
  static constexpr double kGridTolerance = 0.25;  ///< |t - grid time| / dt up to which the plan keeps the grid
  static constexpr int kMaxJumpRejections = 3;
  int jump_rejections_ = 0;
  int failed_line_searches_ = 0;  ///< consecutive updates with kLineSearchFailed
  bool started_ = false;
  double solver_t0_ = 0.0;       ///< start time of the solver's stored solution
  double last_good_cost_ = 0.0;
  std::vector<Eigen::VectorXd> guess_x_, guess_u_;
  Eigen::VectorXd tail_input_;
};

}  // namespace alma::planner
