// One SLQ iteration on a linear-quadratic problem equals the dense KKT solution (with and without
// projected state-input equalities, from feasible and infeasible initial guesses).
#include "alma/ocp_solver/lq_problem.hpp"
#include "alma/ocp_solver/slq_solver.hpp"

#include <Eigen/LU>
#include <gtest/gtest.h>

#include <random>

namespace alma::ocp {
namespace {

struct KktSolution {
  std::vector<VectorXd> x, u;
};

// Dense KKT of the LQ problem in w = (x_0, u_0, x_1, u_1, ..., x_N).
KktSolution SolveKkt(const LqProblem& p, const VectorXd& x0) {
  const auto d = p.Dimensions();
  const int nx = d.nx, nu = d.nu, N = d.nodes;
  const int nw = N * (nx + nu) + nx;
  auto xi = [&](int k) { return k * (nx + nu); };
  auto ui = [&](int k) { return k * (nx + nu) + nx; };
  int nc = nx + N * nx;
  for (const auto& s : p.Stages()) nc += static_cast<int>(s.e.size());
  MatrixXd H = MatrixXd::Zero(nw, nw), E = MatrixXd::Zero(nc, nw);
  VectorXd h = VectorXd::Zero(nw), b = VectorXd::Zero(nc);
  int row = 0;
  E.block(0, xi(0), nx, nx).setIdentity();
  b.head(nx) = x0;
  row = nx;
  for (int k = 0; k < N; ++k) {
    const auto& s = p.Stages()[k];
    H.block(xi(k), xi(k), nx, nx) += s.Q;
    H.block(ui(k), ui(k), nu, nu) += s.R;
    H.block(ui(k), xi(k), nu, nx) += s.P;
    H.block(xi(k), ui(k), nx, nu) += s.P.transpose();
    h.segment(xi(k), nx) += s.q;
    h.segment(ui(k), nu) += s.r;
    E.block(row, xi(k + 1), nx, nx).setIdentity();
    E.block(row, xi(k), nx, nx) = -s.A;
    E.block(row, ui(k), nx, nu) = -s.B;
    b.segment(row, nx) = s.c;
    row += nx;
    const int m = static_cast<int>(s.e.size());
    if (m > 0) {
      E.block(row, xi(k), m, nx) = s.C;
      E.block(row, ui(k), m, nu) = s.D;
      b.segment(row, m) = -s.e;
      row += m;
    }
  }
  H.block(xi(N), xi(N), nx, nx) += p.Qf();
  h.segment(xi(N), nx) += p.qf();
  MatrixXd KKT = MatrixXd::Zero(nw + nc, nw + nc);
  KKT.topLeftCorner(nw, nw) = H;
  KKT.topRightCorner(nw, nc) = E.transpose();
  KKT.bottomLeftCorner(nc, nw) = E;
  VectorXd rhs(nw + nc);
  rhs << -h, b;
  const VectorXd sol = KKT.fullPivLu().solve(rhs);
  EXPECT_LT((KKT * sol - rhs).norm(), 1e-9 * (1.0 + rhs.norm()));
  KktSolution out;
  for (int k = 0; k <= N; ++k) out.x.push_back(sol.segment(xi(k), nx));
  for (int k = 0; k < N; ++k) out.u.push_back(sol.segment(ui(k), nu));
  return out;
}

SolverSettings OneIteration() {
  SolverSettings s;
  s.real_time_iteration = true;
  s.rti_iterations = 1;
  s.regularization = 0.0;  // exact Newton step on a strictly convex LQ problem
  return s;
}

// Max abs difference relative to the size of the reference (1 + max |b|): the m = nu cases have
// trajectories of size 1e2-1e3 (no input freedom on an open-loop unstable system).
double MaxDiff(const std::vector<VectorXd>& a, const std::vector<VectorXd>& b) {
  double m = 0, scale = 1.0;
  for (size_t k = 0; k < a.size(); ++k) {
    m = std::max(m, (a[k] - b[k]).cwiseAbs().maxCoeff());
    scale = std::max(scale, 1.0 + b[k].cwiseAbs().maxCoeff());
  }
  return m / scale;
}

class LqKkt : public ::testing::TestWithParam<int> {};

TEST_P(LqKkt, OneIterationEqualsDenseKkt) {
  const int m = GetParam();
  LqProblem problem = LqProblem::Random(6, 4, 20, m, 1234 + m);
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 1);
  VectorXd x0(6);
  for (int i = 0; i < 6; ++i) x0[i] = n(rng);
  const KktSolution kkt = SolveKkt(problem, x0);

  SlqSolver solver(problem, OneIteration());
  const SolveResult& r = solver.Solve(0.0, x0);
  EXPECT_EQ(r.status, SolveStatus::kRealTimeIterationDone) << ToString(r.status);
  EXPECT_EQ(r.iterations, 1);
  EXPECT_LT(MaxDiff(solver.Solution().x, kkt.x), 1e-8);
  EXPECT_LT(MaxDiff(solver.Solution().u, kkt.u), 1e-8);
  if (m > 0) {
    EXPECT_LT(r.max_equality_violation, 1e-9);
  }

  // Converge-fully mode stops after the second (zero) step.
  SolverSettings full;
  full.regularization = 0.0;
  solver.SetSettings(full);
  const SolveResult& r2 = solver.Solve(0.0, x0);
  EXPECT_EQ(r2.status, SolveStatus::kConverged) << ToString(r2.status);
  EXPECT_LT(MaxDiff(solver.Solution().u, kkt.u), 1e-8);
}

TEST_P(LqKkt, InfeasibleInitialGuessStillOneIteration) {
  // A random (dynamically infeasible) state and input guess: the defects enter the Riccati recursion and
  // the closed-loop rollout closes them, so one iteration is still exact for an LQ problem.
  const int m = GetParam();
  LqProblem problem = LqProblem::Random(5, 3, 15, m, 99 + m);
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1);
  VectorXd x0 = VectorXd::Constant(5, 0.3);
  std::vector<VectorXd> xg(16, VectorXd::Zero(5)), ug(15, VectorXd::Zero(3));
  for (auto& v : xg)
    for (int i = 0; i < v.size(); ++i) v[i] = n(rng);
  for (auto& v : ug)
    for (int i = 0; i < v.size(); ++i) v[i] = n(rng);
  const KktSolution kkt = SolveKkt(problem, x0);
  SolverSettings settings = OneIteration();
  // The l1 merit is exact for a penalty above the equality/dynamics multipliers; with m = nu the inputs
  // are fixed by the equalities of an open-loop unstable system and the multipliers reach O(1e3).
  settings.equality_merit_penalty = 1e5;
  SlqSolver solver(problem, settings);
  solver.SetInitialGuess(xg, ug);
  const SolveResult& r = solver.Solve(0.0, x0);
  EXPECT_EQ(r.status, SolveStatus::kRealTimeIterationDone) << ToString(r.status);
  EXPECT_LT(MaxDiff(solver.Solution().x, kkt.x), 1e-8);
  EXPECT_LT(MaxDiff(solver.Solution().u, kkt.u), 1e-8);
}

TEST_P(LqKkt, FeedbackGainsAreTheKktSensitivity) {
  // u_k(x0 + d) - u_k(x0) = K_k (x_k(x0 + d) - x_k(x0)) for the optimal affine policy of an LQ problem.
  const int m = GetParam();
  LqProblem problem = LqProblem::Random(4, 3, 10, m, 5 + m);
  VectorXd x0 = VectorXd::LinSpaced(4, -1.0, 1.0);
  SlqSolver solver(problem, OneIteration());
  solver.Solve(0.0, x0);
  const Trajectory sol = solver.Solution();
  VectorXd d = VectorXd::Zero(4);
  d[1] = 0.37;
  d[3] = -0.2;
  const KktSolution kkt = SolveKkt(problem, x0 + d);
  for (int k = 0; k < 10; ++k) {
    const VectorXd predicted = sol.u[k] + sol.K[k] * (kkt.x[k] - sol.x[k]);
    EXPECT_LT((predicted - kkt.u[k]).cwiseAbs().maxCoeff(), 1e-8) << "stage " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(Equalities, LqKkt, ::testing::Values(0, 1, 2, 3));

TEST(LqKktLarger, EqualityCountVariesPerStage) {
  // m_k = 0, 1, 2, 3, 0, 1, ... rows (as with gait-dependent constraints), against the dense KKT.
  LqProblem base = LqProblem::Random(6, 4, 16, 3, 21);
  auto stages = base.Stages();
  for (size_t k = 0; k < stages.size(); ++k) {
    const int m = static_cast<int>(k % 4);
    stages[k].C = MatrixXd(stages[k].C.topRows(m));
    stages[k].D = MatrixXd(stages[k].D.topRows(m));
    stages[k].e = VectorXd(stages[k].e.head(m));
  }
  LqProblem problem(stages, base.Qf(), base.qf());
  const VectorXd x0 = VectorXd::LinSpaced(6, 1.0, -1.0);
  const KktSolution kkt = SolveKkt(problem, x0);
  SlqSolver solver(problem, OneIteration());
  const SolveResult& r = solver.Solve(0.0, x0);
  EXPECT_EQ(r.status, SolveStatus::kRealTimeIterationDone) << ToString(r.status);
  EXPECT_LT(MaxDiff(solver.Solution().x, kkt.x), 1e-8);
  EXPECT_LT(MaxDiff(solver.Solution().u, kkt.u), 1e-8);
}

TEST(LqKktLarger, ManyEqualitiesAndThreads) {
  // Larger stages (nx 12, nu 10, 6 equalities) so that several reflectors act on every block, 2 threads.
  LqProblem problem = LqProblem::Random(12, 10, 12, 6, 77);
  const VectorXd x0 = VectorXd::LinSpaced(12, -0.5, 0.7);
  const KktSolution kkt = SolveKkt(problem, x0);
  SolverSettings s = OneIteration();
  s.threads = 2;
  SlqSolver solver(problem, s);
  const SolveResult& r = solver.Solve(0.0, x0);
  EXPECT_EQ(r.status, SolveStatus::kRealTimeIterationDone) << ToString(r.status);
  EXPECT_LT(MaxDiff(solver.Solution().x, kkt.x), 1e-8);
  EXPECT_LT(MaxDiff(solver.Solution().u, kkt.u), 1e-8);
  EXPECT_LT(r.max_equality_violation, 1e-9);
}

// Inputs that no equality involves (zero columns of D: decoupled from the pivots of the condensation, ordered
// last and skipped in the products with M), stages without equalities, and stages with more or fewer pivots
// than coupled free inputs: one iteration still equals the dense KKT solution.
TEST(LqKktLarger, InputsDecoupledFromTheEqualities) {
  const int nx = 6, nu = 6, N = 15;
  const LqProblem base = LqProblem::Random(nx, nu, N, 4, 99);
  std::vector<LqProblem::Stage> stages = base.Stages();
  for (int k = 0; k < N; ++k) {
    auto& st = stages[k];
    const int m = k < 3 ? 0 : (k % 3 == 0 ? 1 : (k % 3 == 1 ? 3 : 4));
    st.C.conservativeResize(m, nx);
    st.D.conservativeResize(m, nu);
    st.e.conservativeResize(m);
    if (m > 0) st.D.rightCols(k % 2 == 0 ? 2 : 1).setZero();
  }
  LqProblem problem(stages, base.Qf(), base.qf());
  const VectorXd x0 = VectorXd::LinSpaced(nx, -1.0, 1.0);
  const KktSolution kkt = SolveKkt(problem, x0);
  SlqSolver solver(problem, OneIteration());
  const SolveResult& r = solver.Solve(0.0, x0);
  EXPECT_EQ(r.status, SolveStatus::kRealTimeIterationDone) << ToString(r.status);
  EXPECT_LT(MaxDiff(solver.Solution().x, kkt.x), 1e-8);
  EXPECT_LT(MaxDiff(solver.Solution().u, kkt.u), 1e-8);
  EXPECT_LT(r.max_equality_violation, 1e-9);
  EXPECT_EQ(r.dependent_equalities, 0);
}

TEST(LqProblem, BadSizesThrow) {
  LqProblem p = LqProblem::Random(3, 2, 4, 1, 1);
  auto stages = p.Stages();
  stages[2].B = MatrixXd::Zero(3, 3);
  EXPECT_THROW(LqProblem(stages, p.Qf(), p.qf()), std::invalid_argument);
}

TEST(SlqSolver, BadInputsAreRejected) {
  LqProblem p = LqProblem::Random(3, 2, 4, 0, 1);
  SolverSettings bad;
  bad.min_step = 0.0;
  EXPECT_THROW(SlqSolver(p, bad), std::invalid_argument);
  SlqSolver solver(p, SolverSettings{});
  EXPECT_EQ(solver.Solve(0.0, VectorXd::Zero(2)).status, SolveStatus::kInvalidInput);
  VectorXd nan = VectorXd::Zero(3);
  nan[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solver.Solve(0.0, nan).status, SolveStatus::kInvalidInput);
  EXPECT_THROW(solver.SetInitialGuess({}, std::vector<VectorXd>(3, VectorXd::Zero(2))), std::invalid_argument);
  EXPECT_THROW(solver.SetInitialGuess({}, std::vector<VectorXd>(4, VectorXd::Zero(3))), std::invalid_argument);
  SolverSettings threads;
  threads.threads = 2;
  EXPECT_THROW(solver.SetSettings(threads), std::invalid_argument);
  try {
    solver.SetInitialGuess({}, std::vector<VectorXd>(3, VectorXd::Zero(2)));
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("N = 4"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace alma::ocp
