#pragma once
// Constrained discrete-time SLQ / iLQR solver for the optimal control problem (2.1) (thesis sec. 2.4,
// refs [16, 17, 19]: Farshidian et al. 2017, Sleiman et al. 2021), see docs/solver.md.
//
// One iteration:
//  1. LQ approximation of the problem at the nominal trajectory, in parallel over nodes (persistent pool);
//  2. inequalities h >= 0 become cost terms: relaxed log barrier mu B(h) or PHR augmented Lagrangian;
//  3. backward Riccati pass with the state-input equalities e + C dx + D du = 0 projected out: each stage is
//     condensed in the parallel LQ phase (Gauss-Jordan with complete pivoting: du_P = Yx dx + y - M z,
//     du_F = z, null-space basis N = [-M; I]), Riccati in z (nu - m), Levenberg-Marquardt regularisation
//     reg |P_null du|^2 (as with an orthonormal basis) with retry;
//  4. forward pass: closed-loop rollout u = u_nom + alpha k + K (x - x_nom) through the true dynamics,
//     backtracking line search (Armijo) on the l1 exact-penalty merit
//     cost + penalties + equality_merit_penalty * (sum |g|_1 + sum |defects|_1).
// Iterations allocate nothing and throw nothing: failures are reported through SolveStatus.
#include "alma/ocp_solver/problem.hpp"

#include <memory>
#include <vector>

namespace alma::ocp {

enum class InequalityMethod { kRelaxedBarrier, kAugmentedLagrangian };

struct SolverSettings {
  int max_iterations = 50;            ///< converge-fully mode
  bool real_time_iteration = false;   ///< if true, do exactly `rti_iterations` iterations (MPC mode)
  int rti_iterations = 1;
  double cost_tolerance = 1e-6;       ///< relative merit decrease to stop
  double constraint_tolerance = 1e-4; ///< max |g| to count as converged (and max(0,-h) with the AL)
  int threads = 1;                    ///< worker threads for the LQ approximation and rollouts (persistent pool)
  InequalityMethod inequality_method = InequalityMethod::kRelaxedBarrier;
  double barrier_mu = 1e-2, barrier_delta = 1e-3;    ///< relaxed log barrier (Feller/Ebenbauer style)
  double al_penalty = 10.0, al_penalty_growth = 5.0; ///< augmented Lagrangian settings
  double equality_merit_penalty = 100.0;  ///< merit = cost + penalty terms + this * (sum |g|_1 + |defects|_1)
  double min_step = 1e-3;
  double armijo = 1e-4;                              ///< backtracking line search on the merit
  double regularization = 1e-6, max_regularization = 1e6;  ///< Levenberg-Marquardt on Quu (projected)
  /// RTI mode only: take the largest step whose rollout is finite, without the merit test (one rollout per
  /// iteration, as in acados/OCS2 real-time iterations). Default off: backtracking on the merit.
  bool rti_full_step = false;
  bool print = false;
};

enum class SolveStatus {
  kConverged,
  kMaxIterations,
  kRealTimeIterationDone,
  kLineSearchFailed,
  kNumericalFailure,
  kInvalidInput
};
const char* ToString(SolveStatus);

struct Timing {
  double lq_ms = 0, backward_ms = 0, forward_ms = 0, total_ms = 0;
  double step = 0;  ///< accepted line-search step alpha (0: rejected)
  int rollouts = 0; ///< closed-loop rollouts evaluated by the line search
  double regularization = 0;  ///< Levenberg-Marquardt shift used by the backward pass
};

struct SolveResult {
  SolveStatus status = SolveStatus::kInvalidInput;
  int iterations = 0;
  double cost = 0;  ///< sum of stage and terminal costs of the solution (no penalty terms)
  double merit = 0;
  double max_equality_violation = 0;    ///< max |g| over all stages
  double max_inequality_violation = 0;  ///< max(0, -h) over all stages and the terminal node
  /// Equality rows (summed over stages, last backward pass) whose D_i was linearly dependent on the other
  /// rows (e.g. D_i = 0): not projected but penalised with (equality_merit_penalty / 2) |g_i|^2 in the model.
  int dependent_equalities = 0;
  std::vector<Timing> iteration_timings;  ///< reserved to max_iterations (no allocation in the loop)
};

/// The solution: trajectories and the affine feedback policy u = u_ff + K (x - x_nom) (K nu x nx per stage).
/// x has N+1 entries (nx), u and K have N entries (nu, nu x nx); u is u_ff, x is x_nom.
struct Trajectory {
  std::vector<VectorXd> x;
  std::vector<VectorXd> u;
  std::vector<MatrixXd> K;
};

class SlqSolver {
 public:
  /// Allocates everything. Throws std::invalid_argument on bad dimensions or settings.
  SlqSolver(Problem& problem, SolverSettings settings);
  ~SlqSolver();
  SlqSolver(const SlqSolver&) = delete;
  SlqSolver& operator=(const SlqSolver&) = delete;

  /// Warm start: initial guess (x: N+1 states, used as the nominal of the first iteration, which may be
  /// dynamically infeasible; u: N inputs). An empty x means "roll out u from x0". Throws on bad sizes.
  void SetInitialGuess(const std::vector<VectorXd>& x, const std::vector<VectorXd>& u);
  /// Shift the stored solution by `shift_nodes` (MPC receding horizon), repeating the last input, state
  /// and gain (and the augmented-Lagrangian multipliers). Allocation-free.
  void ShiftSolution(int shift_nodes);
  /// Replaces the stored input of stage k (0 <= k < N, size nu), e.g. a shifted tail whose contact mode changed,
  /// and clears its feedback gain (it belonged to the old input). Allocation-free; throws std::invalid_argument on a bad index or size (not on the real-time path).
  void SetSolutionInput(int k, const VectorXd& u);
  /// One public non-virtual entry point: validates, times and fills the result. x0: nx.
  /// On kNumericalFailure / kInvalidInput the previous solution is kept intact.
  const SolveResult& Solve(double t0, const VectorXd& x0);
  const Trajectory& Solution() const;
  const SolveResult& Result() const;
  const SolverSettings& Settings() const;
  /// No reallocation of the workspaces; `threads` cannot change after construction (throws).
  void SetSettings(const SolverSettings&);
  const ProblemDimensions& Dimensions() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace alma::ocp
