#pragma once
// The discrete-time optimal control problem (thesis (2.1)) as seen by the SLQ solver.
//
//   min_u  Phi_f(x_N) + sum_{k=0}^{N-1} l(x_k, u_k, k)
//   s.t.   x_{k+1} = f(x_k, u_k, k)          (the problem integrates its own dynamics, e.g. Euler/RK)
//          x_0 = x0
//          g(x_k, u_k, k) = 0                 state-input equalities, projected out by the solver
//          h(x_k, u_k, k) >= 0                inequalities, relaxed barrier or augmented Lagrangian
//          h_f(x_N) >= 0                      terminal inequalities
//
// Pure state equalities g_2(x) = 0 of (2.1) must be given to the solver as state-input equalities of the
// next stage (e.g. g_2(f(x, u)) = 0), because the projection needs D = dg/du with full row rank.
#include <Eigen/Core>

namespace alma::ocp {
using Eigen::MatrixXd;
using Eigen::VectorXd;

/// Sizes fixed at configure time. Per-node constraint counts may vary but never exceed the maxima.
struct ProblemDimensions {
  int nx = 0, nu = 0;
  int nodes = 0;              ///< N: number of intervals; states x_0..x_N, inputs u_0..u_{N-1}
  int max_equalities = 0;     ///< state-input equalities per stage (projected), e + C dx + D du = 0
  int max_inequalities = 0;   ///< per stage, h + Hx dx + Hu du >= 0
  int max_terminal_inequalities = 0;  ///< terminal, h(x_N) >= 0 (may be 0)
};

/// Values at one stage (used by rollouts/line search). Vectors are pre-sized by the solver to the maxima;
/// the problem sets num_equalities / num_inequalities and fills the leading entries.
/// The solver zeroes every vector and count before each call, so a problem may accumulate into them.
struct StageValues {
  VectorXd x_next;           ///< nx: f(x_k, u_k, k)
  double cost = 0.0;         ///< stage cost l(x,u,k)  (already multiplied by dt if the problem wants)
  int num_equalities = 0;    ///< <= max_equalities, and <= nu
  VectorXd g;                ///< max_equalities, first num_equalities used
  int num_inequalities = 0;  ///< <= max_inequalities
  VectorXd h;                ///< max_inequalities, first num_inequalities used
};

/// First-order dynamics/constraint and second-order cost approximation at one stage.
/// All matrices are pre-sized to the maxima and zeroed by the solver before each call.
struct StageApproximation : StageValues {
  MatrixXd A, B;     ///< nx x nx, nx x nu : dx_next = A dx + B du
  VectorXd q, r;     ///< cost gradient, nx, nu
  MatrixXd Q, R, P;  ///< cost Hessian (Gauss-Newton): Q nx x nx, R nu x nu, P nu x nx (d2l/du dx)
  MatrixXd C, D;     ///< equalities: max_eq x nx, max_eq x nu (rows 0..num_equalities-1 used)
  MatrixXd Hx, Hu;   ///< inequalities: max_ineq x nx, max_ineq x nu
};

/// Terminal cost Phi_f(x_N) and terminal inequalities h_f(x_N) >= 0.
struct TerminalValues {
  double cost = 0.0;
  int num_inequalities = 0;  ///< <= max_terminal_inequalities
  VectorXd h;                ///< max_terminal_inequalities
};
/// Terminal quadratic approximation: gradient q (nx), Hessian Q (nx x nx), inequality Jacobian Hx.
struct TerminalApproximation : TerminalValues {
  VectorXd q;
  MatrixXd Q;
  MatrixXd Hx;  ///< max_terminal_inequalities x nx
};

/// The optimal control problem (2.1). Implemented by the planner. Must be thread-safe for different
/// `worker` indices (the solver calls Linearize/Evaluate for different k from `worker` threads 0..threads-1
/// concurrently; the problem keeps one scratch workspace per worker). Must not allocate or throw in these calls.
class Problem {
 public:
  virtual ~Problem() = default;
  virtual ProblemDimensions Dimensions() const = 0;
  /// Called once per Solve() before any evaluation (e.g. to refresh references); may allocate.
  virtual void PrepareSolve(double t0) {}
  virtual bool EvaluateStage(int k, const VectorXd& x, const VectorXd& u, int worker, StageValues& out) = 0;
  virtual bool LinearizeStage(int k, const VectorXd& x, const VectorXd& u, int worker,
                              StageApproximation& out) = 0;
  virtual bool EvaluateTerminal(const VectorXd& x, int worker, TerminalValues& out) = 0;
  virtual bool LinearizeTerminal(const VectorXd& x, int worker, TerminalApproximation& out) = 0;
  // returning false = evaluation failed (non-finite etc.): the solver treats the trial as rejected.
};

}  // namespace alma::ocp
