// Line search / regularisation robustness, non-finite evaluations, thread determinism, warm start and shift.
#include "alma/ocp_solver/lq_problem.hpp"
#include "alma/ocp_solver/penalty.hpp"
#include "alma/ocp_solver/slq_solver.hpp"
#include "unicycle.hpp"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace alma::ocp {
namespace {

using test::UnicycleParams;
using test::UnicycleProblem;

// Scalar integrator x+ = x + dt u with the non-convex input cost (u^2 - 1)^2 dt and a terminal target.
// Its exact Hessian 12 u^2 - 4 is negative for |u| < 0.58: the projected Quu is indefinite at the start.
class DoubleWellProblem : public Problem {
 public:
  static constexpr int kN = 20;
  static constexpr double kDt = 0.1, kTarget = 0.3, kWf = 10.0;
  ProblemDimensions Dimensions() const override {
    ProblemDimensions d;
    d.nx = 1;
    d.nu = 1;
    d.nodes = kN;
    return d;
  }
  bool EvaluateStage(int, const VectorXd& x, const VectorXd& u, int, StageValues& out) override {
    out.x_next[0] = x[0] + kDt * u[0];
    out.cost = kDt * std::pow(u[0] * u[0] - 1.0, 2);
    return true;
  }
  bool LinearizeStage(int k, const VectorXd& x, const VectorXd& u, int w, StageApproximation& out) override {
    EvaluateStage(k, x, u, w, out);
    out.A(0, 0) = 1.0;
    out.B(0, 0) = kDt;
    out.r[0] = kDt * 4.0 * u[0] * (u[0] * u[0] - 1.0);
    out.R(0, 0) = kDt * (12.0 * u[0] * u[0] - 4.0);
    return true;
  }
  bool EvaluateTerminal(const VectorXd& x, int, TerminalValues& out) override {
    out.cost = 0.5 * kWf * std::pow(x[0] - kTarget, 2);
    return true;
  }
  bool LinearizeTerminal(const VectorXd& x, int w, TerminalApproximation& out) override {
    EvaluateTerminal(x, w, out);
    out.q[0] = kWf * (x[0] - kTarget);
    out.Q(0, 0) = kWf;
    return true;
  }
  static double TotalCost(const std::vector<double>& u) {
    double x = 0, J = 0;
    for (double v : u) {
      J += kDt * std::pow(v * v - 1.0, 2);
      x += kDt * v;
    }
    return J + 0.5 * kWf * std::pow(x - kTarget, 2);
  }
};

TEST(Penalty, DerivativesMatchFiniteDifferencesAndBarrierIsC2) {
  const double mu = 0.3, delta = 0.05, lambda = 2.0, rho = 7.0, e = 1e-6;
  for (double h : {-1.0, -0.1, 0.0, 0.02, 0.049, 0.051, 0.3, 2.0}) {
    const PenaltyValue b = RelaxedBarrier(h, mu, delta);
    const PenaltyValue bp = RelaxedBarrier(h + e, mu, delta), bm = RelaxedBarrier(h - e, mu, delta);
    EXPECT_NEAR(b.d1, (bp.value - bm.value) / (2 * e), 1e-5 * (1 + std::abs(b.d1))) << h;
    EXPECT_NEAR(b.d2, (bp.d1 - bm.d1) / (2 * e), 1e-4 * (1 + std::abs(b.d2))) << h;
    EXPECT_GT(b.d2, 0.0);
    const PenaltyValue a = AugmentedLagrangian(h, lambda, rho);
    const PenaltyValue ap = AugmentedLagrangian(h + e, lambda, rho), am = AugmentedLagrangian(h - e, lambda, rho);
    EXPECT_NEAR(a.d1, (ap.value - am.value) / (2 * e), 1e-5 * (1 + std::abs(a.d1))) << h;
  }
  // C2 at h = delta: value and both derivatives continuous.
  const PenaltyValue lo = RelaxedBarrier(delta * (1 - 1e-12), mu, delta), hi = RelaxedBarrier(delta * (1 + 1e-12), mu, delta);
  EXPECT_NEAR(lo.value, hi.value, 1e-9);
  EXPECT_NEAR(lo.d1, hi.d1, 1e-7);
  EXPECT_NEAR(lo.d2, hi.d2, 1e-5 * hi.d2);
  EXPECT_EQ(AugmentedLagrangianUpdate(0.5, 2.0, 7.0), 0.0);
  EXPECT_DOUBLE_EQ(AugmentedLagrangianUpdate(0.1, 2.0, 7.0), 1.3);
}

TEST(Robustness, NonConvexCostConvergesToALocalMinimum) {
  DoubleWellProblem problem;
  SolverSettings s;
  s.max_iterations = 100;
  s.cost_tolerance = 1e-12;
  SlqSolver solver(problem, s);
  // Start inside the concave region |u| < 0.58, not symmetric across stages (a symmetric start stays on
  // the symmetric saddle of this problem).
  std::vector<VectorXd> guess;
  std::vector<double> u0;
  for (int k = 0; k < DoubleWellProblem::kN; ++k) {
    u0.push_back(0.05 + 0.2 * std::sin(1.3 * k));
    guess.push_back(VectorXd::Constant(1, u0.back()));
  }
  solver.SetInitialGuess({}, guess);
  const SolveResult& r = solver.Solve(0.0, VectorXd::Zero(1));
  ASSERT_EQ(r.status, SolveStatus::kConverged) << ToString(r.status);
  std::vector<double> u;
  for (const auto& v : solver.Solution().u) u.push_back(v[0]);
  EXPECT_LT(r.cost, DoubleWellProblem::TotalCost(u0));
  EXPECT_NEAR(r.cost, DoubleWellProblem::TotalCost(u), 1e-12);
  // First-order optimality (central differences of the total cost) and a positive curvature per input.
  for (int k = 0; k < DoubleWellProblem::kN; ++k) {
    const double h = 1e-5;
    std::vector<double> up = u, um = u;
    up[k] += h;
    um[k] -= h;
    const double g = (DoubleWellProblem::TotalCost(up) - DoubleWellProblem::TotalCost(um)) / (2 * h);
    const double c =
        (DoubleWellProblem::TotalCost(up) - 2 * DoubleWellProblem::TotalCost(u) + DoubleWellProblem::TotalCost(um)) /
        (h * h);
    EXPECT_LT(std::abs(g), 1e-5) << "stage " << k;
    EXPECT_GT(c, 0.0) << "stage " << k;
  }
  // Second-order: the full finite-difference Hessian of the reduced cost is positive definite.
  const int n = DoubleWellProblem::kN;
  Eigen::MatrixXd H(n, n);
  const double h = 1e-4;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      auto at = [&](double di, double dj) {
        std::vector<double> v = u;
        v[i] += di;
        v[j] += dj;
        return DoubleWellProblem::TotalCost(v);
      };
      H(i, j) = (at(h, h) - at(h, -h) - at(-h, h) + at(-h, -h)) / (4 * h * h);
    }
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
}

// Wraps a problem and injects failures.
class FaultyProblem : public Problem {
 public:
  explicit FaultyProblem(Problem& inner) : inner_(inner) {}
  bool nan_in_linearization = false;   ///< LinearizeStage(5) returns true with a NaN in Q
  bool fail_linearization = false;     ///< LinearizeStage(5) returns false
  int reject_evaluations = 0;          ///< after the first linearisation: this many EvaluateStage(5) fail
  int rejected = 0;
  bool armed = false;

  ProblemDimensions Dimensions() const override { return inner_.Dimensions(); }
  bool EvaluateStage(int k, const VectorXd& x, const VectorXd& u, int w, StageValues& out) override {
    if (k == 5 && armed && rejected < reject_evaluations) {
      ++rejected;
      return false;
    }
    return inner_.EvaluateStage(k, x, u, w, out);
  }
  bool LinearizeStage(int k, const VectorXd& x, const VectorXd& u, int w, StageApproximation& out) override {
    armed = true;
    const bool ok = inner_.LinearizeStage(k, x, u, w, out);
    if (k == 5 && fail_linearization) return false;
    if (k == 5 && nan_in_linearization) out.Q(0, 0) = std::numeric_limits<double>::quiet_NaN();
    return ok;
  }
  bool EvaluateTerminal(const VectorXd& x, int w, TerminalValues& out) override {
    return inner_.EvaluateTerminal(x, w, out);
  }
  bool LinearizeTerminal(const VectorXd& x, int w, TerminalApproximation& out) override {
    return inner_.LinearizeTerminal(x, w, out);
  }

 private:
  Problem& inner_;
};

bool SameTrajectory(const Trajectory& a, const Trajectory& b) {
  for (size_t k = 0; k < a.x.size(); ++k)
    if (a.x[k] != b.x[k]) return false;
  for (size_t k = 0; k < a.u.size(); ++k)
    if (a.u[k] != b.u[k] || a.K[k] != b.K[k]) return false;
  return true;
}

TEST(Robustness, NonFiniteLinearizationKeepsThePreviousSolution) {
  UnicycleProblem inner;
  FaultyProblem problem(inner);
  SolverSettings s;
  s.max_iterations = 5;
  SlqSolver solver(problem, s);
  const VectorXd x0 = VectorXd::Zero(3);
  const SolveResult& first = solver.Solve(0.0, x0);
  ASSERT_NE(first.status, SolveStatus::kNumericalFailure);
  const Trajectory before = solver.Solution();

  problem.nan_in_linearization = true;
  EXPECT_EQ(solver.Solve(0.0, x0).status, SolveStatus::kNumericalFailure);
  EXPECT_TRUE(SameTrajectory(before, solver.Solution()));
  problem.nan_in_linearization = false;
  problem.fail_linearization = true;
  EXPECT_EQ(solver.Solve(0.0, x0).status, SolveStatus::kNumericalFailure);
  EXPECT_TRUE(SameTrajectory(before, solver.Solution()));
  problem.fail_linearization = false;
  // And it recovers from the kept solution.
  EXPECT_NE(solver.Solve(0.0, x0).status, SolveStatus::kNumericalFailure);
}

TEST(Robustness, RejectedTrialsBacktrackAndStillConverge) {
  UnicycleProblem inner;
  FaultyProblem problem(inner);
  problem.reject_evaluations = 3;  // alpha = 1, 1/2, 1/4 of the first line search fail
  SolverSettings s;
  s.max_iterations = 100;
  s.cost_tolerance = 1e-9;
  SlqSolver solver(problem, s);
  const SolveResult& r = solver.Solve(0.0, VectorXd::Zero(3));
  EXPECT_EQ(problem.rejected, 3);
  EXPECT_EQ(r.status, SolveStatus::kConverged) << ToString(r.status);

  UnicycleProblem clean;
  SlqSolver reference(clean, s);
  const SolveResult& rr = reference.Solve(0.0, VectorXd::Zero(3));
  EXPECT_NEAR(r.cost, rr.cost, 1e-6);
}

TEST(Robustness, DeterministicAcrossThreadCounts) {
  for (auto method : {InequalityMethod::kRelaxedBarrier, InequalityMethod::kAugmentedLagrangian}) {
    std::vector<Trajectory> solutions;
    std::vector<int> iterations;
    for (int threads : {1, 2, 3}) {
      UnicycleProblem problem;
      SolverSettings s;
      s.threads = threads;
      s.inequality_method = method;
      s.al_penalty = 1000;
      s.max_iterations = 60;
      SlqSolver solver(problem, s);
      const SolveResult& r = solver.Solve(0.0, VectorXd::Zero(3));
      EXPECT_NE(r.status, SolveStatus::kNumericalFailure);
      solutions.push_back(solver.Solution());
      iterations.push_back(r.iterations);
    }
    for (size_t i = 1; i < solutions.size(); ++i) {
      EXPECT_EQ(iterations[i], iterations[0]);
      EXPECT_TRUE(SameTrajectory(solutions[0], solutions[i])) << "threads " << i + 1;
    }
  }
}

TEST(Mpc, RealTimeIterationDoesExactlyTheRequestedIterations) {
  UnicycleProblem problem;
  SolverSettings s;
  s.real_time_iteration = true;
  s.rti_iterations = 3;
  SlqSolver solver(problem, s);
  const SolveResult& r = solver.Solve(0.0, VectorXd::Zero(3));
  EXPECT_EQ(r.status, SolveStatus::kRealTimeIterationDone) << ToString(r.status);
  EXPECT_EQ(r.iterations, 3);
  EXPECT_EQ(r.iteration_timings.size(), 3u);
  for (const Timing& t : r.iteration_timings) {
    EXPECT_GE(t.total_ms, t.backward_ms);
    EXPECT_GE(t.backward_ms, 0.0);
  }
}

TEST(Mpc, FullStepRtiUsesOneRolloutPerIteration) {
  UnicycleProblem problem;
  SolverSettings s;
  s.real_time_iteration = true;
  s.rti_iterations = 5;
  s.rti_full_step = true;
  SlqSolver solver(problem, s);
  const SolveResult& r = solver.Solve(0.0, VectorXd::Zero(3));
  EXPECT_EQ(r.status, SolveStatus::kRealTimeIterationDone) << ToString(r.status);
  ASSERT_EQ(r.iteration_timings.size(), 5u);
  for (const Timing& t : r.iteration_timings) {
    EXPECT_EQ(t.rollouts, 1);
    EXPECT_EQ(t.step, 1.0);
  }
  // With the merit line search the first iterations backtrack on this problem.
  s.rti_full_step = false;
  SlqSolver backtracking(problem, s);
  const SolveResult& rb = backtracking.Solve(0.0, VectorXd::Zero(3));
  int rollouts = 0;
  for (const Timing& t : rb.iteration_timings) rollouts += t.rollouts;
  EXPECT_GT(rollouts, 5);
}

TEST(Mpc, ShiftAndWarmStartTrackTheConvergedSolution) {
  // Converge, then run a receding-horizon loop on the exact model: shift by one node, start from the
  // predicted state, one RTI iteration per step. The warm-started RTI solution must stay close to the
  // shifted optimum and keep the equalities satisfied.
  UnicycleParams p;
  p.nodes = 40;
  UnicycleProblem problem(p);
  SolverSettings s;
  s.max_iterations = 100;
  SlqSolver solver(problem, s);
  ASSERT_EQ(solver.Solve(0.0, VectorXd::Zero(3)).status, SolveStatus::kConverged);
  SolverSettings rti = s;
  rti.real_time_iteration = true;
  rti.rti_iterations = 1;
  solver.SetSettings(rti);
  for (int step = 0; step < 5; ++step) {
    const Trajectory previous = solver.Solution();
    const VectorXd x0 = previous.x[1];
    solver.ShiftSolution(1);
    for (int k = 0; k + 1 < p.nodes; ++k) EXPECT_EQ(solver.Solution().u[k], previous.u[k + 1]);
    EXPECT_EQ(solver.Solution().u[p.nodes - 1], previous.u[p.nodes - 1]);  // last input repeated
    const SolveResult& r = solver.Solve(0.1 * (step + 1), x0);
    EXPECT_EQ(r.status, SolveStatus::kRealTimeIterationDone) << ToString(r.status);
    // One Gauss-Newton step from the shifted guess (its tail repeats the last input): the nonlinear
    // equality s = v sin(theta) keeps a second-order residual.
    EXPECT_LT(r.max_equality_violation, 5e-3);
    EXPECT_EQ((solver.Solution().x[0] - x0).norm(), 0.0);
    for (int k = 0; k + 2 < p.nodes; ++k) {
      EXPECT_LT((solver.Solution().u[k] - previous.u[k + 1]).cwiseAbs().maxCoeff(), 5e-2) << "step " << step;
    }
  }
}

TEST(Mpc, WarmStartFromTheSolutionConvergesImmediately) {
  UnicycleProblem problem;
  SolverSettings s;
  s.max_iterations = 100;
  s.cost_tolerance = 1e-9;
  SlqSolver solver(problem, s);
  const VectorXd x0 = VectorXd::Zero(3);
  const int cold = solver.Solve(0.0, x0).iterations;
  const SolveResult& warm = solver.Solve(0.0, x0);
  EXPECT_EQ(warm.status, SolveStatus::kConverged);
  EXPECT_LT(warm.iterations, cold);
  EXPECT_LE(warm.iterations, 3);
}

TEST(Robustness, DependentEqualityRowsArePenalisedNotProjected) {
  // A duplicated (consistent) equality row and a zero row (0 = 0): the solution equals the one of the
  // problem with the independent rows only, and the solver reports the dependent rows.
  LqProblem base = LqProblem::Random(3, 4, 5, 2, 11);
  auto stages = base.Stages();
  auto& st = stages[2];
  MatrixXd C(4, 3), D(4, 4);
  VectorXd e(4);
  C << st.C, st.C.row(0), MatrixXd::Zero(1, 3);
  D << st.D, st.D.row(0), MatrixXd::Zero(1, 4);
  e << st.e, st.e[0], 0.0;
  auto redundant = stages;
  redundant[2].C = C;
  redundant[2].D = D;
  redundant[2].e = e;
  LqProblem clean(stages, base.Qf(), base.qf());
  LqProblem dup(redundant, base.Qf(), base.qf());
  SolverSettings s;
  s.real_time_iteration = true;
  s.regularization = 0.0;
  SlqSolver a(clean, s), b(dup, s);
  const VectorXd x0 = VectorXd::Constant(3, 0.5);
  ASSERT_EQ(a.Solve(0.0, x0).status, SolveStatus::kRealTimeIterationDone);
  const SolveResult& r = b.Solve(0.0, x0);
  ASSERT_EQ(r.status, SolveStatus::kRealTimeIterationDone) << ToString(r.status);
  EXPECT_EQ(r.dependent_equalities, 2);
  EXPECT_EQ(a.Result().dependent_equalities, 0);
  for (int k = 0; k < 5; ++k) EXPECT_LT((a.Solution().u[k] - b.Solution().u[k]).norm(), 1e-9) << k;
}

// Cubic instability x+ = x + x^3 + u, cost x^2 + u^2. The nominal (x = u = 0, linearisation A = 1) is far
// from x0 = 2: every closed-loop rollout of the LQ policy blows up (finite, about 1e10 after 3 steps). The best
// of those trials must not become the solution: the line search fails and the nominal is kept.
class CubicProblem : public Problem {
 public:
  ProblemDimensions Dimensions() const override {
    ProblemDimensions d;
    d.nx = 1;
    d.nu = 1;
    d.nodes = 3;
    return d;
  }
  bool EvaluateStage(int, const VectorXd& x, const VectorXd& u, int, StageValues& out) override {
    out.x_next[0] = x[0] + x[0] * x[0] * x[0] + u[0];
    out.cost = x[0] * x[0] + u[0] * u[0];
    return true;
  }
  bool LinearizeStage(int k, const VectorXd& x, const VectorXd& u, int w, StageApproximation& out) override {
    EvaluateStage(k, x, u, w, out);
    out.A(0, 0) = 1.0 + 3.0 * x[0] * x[0];
    out.B(0, 0) = 1.0;
    out.q[0] = 2.0 * x[0];
    out.r[0] = 2.0 * u[0];
    out.Q(0, 0) = 2.0;
    out.R(0, 0) = 2.0;
    return true;
  }
  bool EvaluateTerminal(const VectorXd& x, int, TerminalValues& out) override {
    out.cost = x[0] * x[0];
    return true;
  }
  bool LinearizeTerminal(const VectorXd& x, int w, TerminalApproximation& out) override {
    EvaluateTerminal(x, w, out);
    out.q[0] = 2.0 * x[0];
    out.Q(0, 0) = 2.0;
    return true;
  }
};

TEST(Mpc, DivergedRolloutsFromAnInfeasibleNominalAreRejected) {
  CubicProblem problem;
  SolverSettings s;
  s.real_time_iteration = true;
  s.rti_iterations = 1;
  SlqSolver solver(problem, s);
  const std::vector<VectorXd> xs(4, VectorXd::Zero(1)), us(3, VectorXd::Zero(1));
  solver.SetInitialGuess(xs, us);
  const SolveResult& r = solver.Solve(0.0, VectorXd::Constant(1, 2.0));
  EXPECT_EQ(r.status, SolveStatus::kLineSearchFailed) << ToString(r.status);
  ASSERT_EQ(r.iteration_timings.size(), 1u);
  EXPECT_GT(r.iteration_timings[0].rollouts, 1);
  EXPECT_EQ(r.iteration_timings[0].step, 0.0);
  for (const auto& u : solver.Solution().u) EXPECT_EQ(u[0], 0.0);  // the nominal, not a diverged trial
  for (const auto& x : solver.Solution().x) EXPECT_LT(std::abs(x[0]), 1e-12);
}

}  // namespace
}  // namespace alma::ocp
