// Tests of the Goldfarb-Idnani QP solver: KKT conditions, agreement with Ipopt, infeasibility, degeneracy,
// warm start, input validation and zero heap allocations in Solve().
#include "alma/wbc/qp_problems.hpp"
#include "alma/wbc/qp_solver.hpp"
#include "alma/testing/allocation_counter.hpp"
#include "ipopt_qp.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

namespace alma::wbc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

QpStatus SolveQp(QpSolver& solver, const DenseQp& qp) {
  return solver.Solve(qp.H, qp.g, qp.A, qp.b, qp.C, qp.lb, qp.ub);
}

// KKT residuals of (x, y, z) for the QP: stationarity, primal feasibility, dual sign, complementarity.
struct Kkt {
  double stationarity, primal, dual_sign, complementarity;
};

Kkt CheckKkt(const DenseQp& qp, const QpResult& r) {
  const int n = static_cast<int>(qp.g.size());
  const int meq = static_cast<int>(qp.b.size());
  const int min = static_cast<int>(qp.lb.size());
  const Eigen::VectorXd x = r.x.head(n);
  const Eigen::VectorXd y = r.y_eq.head(meq);
  const Eigen::VectorXd z = r.z_in.head(min);
  Kkt k{};
  Eigen::VectorXd grad = qp.H * x + qp.g;
  if (meq > 0) grad -= qp.A.transpose() * y;
  if (min > 0) grad -= qp.C.transpose() * z;
  k.stationarity = grad.lpNorm<Eigen::Infinity>();
  k.primal = meq > 0 ? (qp.A * x - qp.b).lpNorm<Eigen::Infinity>() : 0.0;
  for (int i = 0; i < min; ++i) {
    const double cx = qp.C.row(i).dot(x);
    k.primal = std::max({k.primal, qp.lb(i) - cx, cx - qp.ub(i)});
    // z_i > 0 only at the lower bound, z_i < 0 only at the upper bound.
    if (z(i) > 0) {
      k.complementarity = std::max(k.complementarity, z(i) * (cx - qp.lb(i)));
      if (!std::isfinite(qp.lb(i))) k.dual_sign = std::max(k.dual_sign, z(i));
    } else if (z(i) < 0) {
      k.complementarity = std::max(k.complementarity, -z(i) * (qp.ub(i) - cx));
      if (!std::isfinite(qp.ub(i))) k.dual_sign = std::max(k.dual_sign, -z(i));
    }
    // Sign consistency with the reported active side.
    if (r.in_state(i) == 1) k.dual_sign = std::max(k.dual_sign, -z(i));
    if (r.in_state(i) == -1) k.dual_sign = std::max(k.dual_sign, z(i));
    if (r.in_state(i) == 0) k.dual_sign = std::max(k.dual_sign, std::abs(z(i)));
  }
  return k;
}

void ExpectKkt(const DenseQp& qp, const QpResult& r, double tol) {
  const Kkt k = CheckKkt(qp, r);
  EXPECT_LE(k.stationarity, tol);
  EXPECT_LE(k.primal, tol);
  EXPECT_LE(k.dual_sign, tol);
  EXPECT_LE(k.complementarity, tol);
  EXPECT_NEAR(r.max_violation, std::max(0.0, k.primal), 1e-12);
}

TEST(QpSolver, KktOnRandomProblems) {
  int total_active = 0;
  for (int trial = 0; trial < 60; ++trial) {
    RandomQpOptions o;
    std::mt19937_64 rng(100 + trial);
    o.n = 5 + static_cast<int>(rng() % 56);
    o.m_eq = static_cast<int>(rng() % (o.n / 2 + 1));
    o.m_in = static_cast<int>(rng() % (2 * o.n + 1));
    const DenseQp qp = MakeRandomQp(1000 + trial, o);
    QpSolver solver(o.n, o.m_eq, o.m_in);
    ASSERT_EQ(SolveQp(solver, qp), QpStatus::Optimal) << "trial " << trial;
    SCOPED_TRACE(trial);
    ExpectKkt(qp, solver.result(), 1e-9);
    total_active += solver.result().n_active;
  }
  EXPECT_GT(total_active, 100);  // the problems do exercise the active set
}

TEST(QpSolver, KktOnWbcLikeProblems) {
  for (int trial = 0; trial < 20; ++trial) {
    const DenseQp qp = MakeWbcLikeQp(2000 + trial);
    QpSolver solver(static_cast<int>(qp.g.size()), static_cast<int>(qp.b.size()), static_cast<int>(qp.lb.size()));
    ASSERT_EQ(SolveQp(solver, qp), QpStatus::Optimal) << "trial " << trial;
    SCOPED_TRACE(trial);
    // Forces of hundreds of newtons: stationarity relative to the gradient scale.
    const Kkt k = CheckKkt(qp, solver.result());
    const double scale = 1.0 + qp.g.lpNorm<Eigen::Infinity>() + qp.b.lpNorm<Eigen::Infinity>();
    EXPECT_LE(k.stationarity, 1e-9 * scale);
    EXPECT_LE(k.primal, 1e-9 * scale);
    EXPECT_LE(k.dual_sign, 1e-9 * scale);
    EXPECT_LE(k.complementarity, 1e-9 * scale * scale);
    EXPECT_GT(solver.result().n_active, 2);
    if (trial == 0) std::printf("wbc-like: %d active rows, %d iterations\n", solver.result().n_active,
                                solver.result().iterations);
  }
}

TEST(QpSolver, AgreesWithIpoptOnWbcSizedRandomProblems) {
  for (int trial = 0; trial < 12; ++trial) {
    std::mt19937_64 rng(300 + trial);
    RandomQpOptions o;
    o.n = 30 + static_cast<int>(rng() % 31);
    o.m_eq = 20 + static_cast<int>(rng() % (std::min(40, o.n - 6) - 20 + 1));  // fewer than n
    o.m_in = 50 + static_cast<int>(rng() % 51);
    const DenseQp qp = MakeRandomQp(3000 + trial, o);
    QpSolver solver(o.n, o.m_eq, o.m_in);
    ASSERT_EQ(SolveQp(solver, qp), QpStatus::Optimal) << "trial " << trial;
    const test::IpoptQpResult ref = test::SolveWithIpopt(qp.H, qp.g, qp.A, qp.b, qp.C, qp.lb, qp.ub);
    ASSERT_TRUE(ref.ok) << "Ipopt status " << ref.status;
    const Eigen::VectorXd x = solver.result().x.head(o.n);
    EXPECT_LE((x - ref.x).lpNorm<Eigen::Infinity>(), 1e-6 * (1.0 + x.lpNorm<Eigen::Infinity>())) << trial;
    EXPECT_NEAR(solver.result().objective, ref.objective, 1e-8 * (1.0 + std::abs(ref.objective))) << trial;
  }
}

TEST(QpSolver, AgreesWithIpoptOnWbcLikeProblems) {
  for (int trial = 0; trial < 6; ++trial) {
    const DenseQp qp = MakeWbcLikeQp(4000 + trial);
    const int n = static_cast<int>(qp.g.size());
    QpSolver solver(n, static_cast<int>(qp.b.size()), static_cast<int>(qp.lb.size()));
    ASSERT_EQ(SolveQp(solver, qp), QpStatus::Optimal);
    const test::IpoptQpResult ref = test::SolveWithIpopt(qp.H, qp.g, qp.A, qp.b, qp.C, qp.lb, qp.ub);
    ASSERT_TRUE(ref.ok) << "Ipopt status " << ref.status;
    const Eigen::VectorXd x = solver.result().x.head(n);
    EXPECT_LE((x - ref.x).lpNorm<Eigen::Infinity>(), 1e-5 * (1.0 + x.lpNorm<Eigen::Infinity>())) << trial;
    EXPECT_NEAR(solver.result().objective, ref.objective, 1e-7 * (1.0 + std::abs(ref.objective))) << trial;
  }
}

TEST(QpSolver, UnconstrainedAndBoxAnalytic) {
  // min 0.5 |x|^2 - (3, -3, 0.5)'x with -1 <= x <= 1: x = (1, -1, 0.5).
  DenseQp qp;
  qp.H = Eigen::MatrixXd::Identity(3, 3);
  qp.g = Eigen::Vector3d(-3, 3, -0.5);
  qp.A.resize(0, 3);
  qp.b.resize(0);
  qp.C = Eigen::MatrixXd::Identity(3, 3);
  qp.lb = -Eigen::VectorXd::Ones(3);
  qp.ub = Eigen::VectorXd::Ones(3);
  QpSolver solver(3, 0, 3);
  ASSERT_EQ(SolveQp(solver, qp), QpStatus::Optimal);
  EXPECT_NEAR(solver.result().x(0), 1.0, 1e-14);
  EXPECT_NEAR(solver.result().x(1), -1.0, 1e-14);
  EXPECT_NEAR(solver.result().x(2), 0.5, 1e-14);
  EXPECT_EQ(solver.result().in_state(0), -1);
  EXPECT_EQ(solver.result().in_state(1), 1);
  EXPECT_EQ(solver.result().in_state(2), 0);
  EXPECT_NEAR(solver.result().z_in(0), -2.0, 1e-14);
  EXPECT_NEAR(solver.result().z_in(1), 2.0, 1e-14);
  EXPECT_EQ(solver.result().n_active, 2);
  EXPECT_NEAR(solver.result().objective, 0.5 * (1 + 1 + 0.25) - 3 - 3 - 0.25, 1e-14);
}

TEST(QpSolver, DetectsInfeasibleProblems) {
  // 1) x0 + x1 >= 1 and x0 + x1 <= 0 (two rows).
  {
    DenseQp qp;
    qp.H = Eigen::MatrixXd::Identity(2, 2);
    qp.g = Eigen::Vector2d(0.3, -0.2);
    qp.A.resize(0, 2);
    qp.b.resize(0);
    qp.C.resize(2, 2);
    qp.C << 1, 1, 1, 1;
    qp.lb = Eigen::Vector2d(1.0, -kInf);
    qp.ub = Eigen::Vector2d(kInf, 0.0);
    QpSolver solver(2, 0, 2);
    EXPECT_EQ(SolveQp(solver, qp), QpStatus::Infeasible);
    EXPECT_GT(solver.result().max_violation, 0.5);
  }
  // 2) x_i >= 1 for all i, sum x <= n - 1, plus random equalities that are consistent with x = 1.5.
  {
    const int n = 20;
    std::mt19937_64 rng(7);
    std::normal_distribution<double> normal;
    DenseQp qp;
    qp.H = Eigen::MatrixXd::Identity(n, n);
    qp.g = Eigen::VectorXd::Zero(n);
    qp.A.resize(5, n);
    for (int i = 0; i < qp.A.size(); ++i) qp.A.data()[i] = normal(rng);
    qp.b = qp.A * Eigen::VectorXd::Constant(n, 1.5);
    qp.C.resize(n + 1, n);
    qp.C.topRows(n).setIdentity();
    qp.C.row(n).setOnes();
    qp.lb = Eigen::VectorXd::Constant(n + 1, 1.0);
    qp.ub = Eigen::VectorXd::Constant(n + 1, kInf);
    qp.lb(n) = -kInf;
    qp.ub(n) = n - 1.0;
    QpSolver solver(n, 5, n + 1);
    EXPECT_EQ(SolveQp(solver, qp), QpStatus::Infeasible);
  }
  // 3) inconsistent redundant equalities: row2 = row0 + row1 but b2 != b0 + b1.
  {
    DenseQp qp;
    qp.H = Eigen::MatrixXd::Identity(4, 4);
    qp.g = Eigen::VectorXd::Ones(4);
    qp.A.resize(3, 4);
    qp.A << 1, 2, 0, 1, 0, 1, 1, 0, 1, 3, 1, 1;
    qp.b = Eigen::Vector3d(1, 2, 4);
    qp.C.resize(0, 4);
    qp.lb.resize(0);
    qp.ub.resize(0);
    QpSolver solver(4, 3, 0);
    EXPECT_EQ(SolveQp(solver, qp), QpStatus::Infeasible);
  }
  // 4) random WBC-sized problem made infeasible: an equality pushes one variable beyond an inequality.
  {
    RandomQpOptions o;
    o.n = 40;
    o.m_eq = 25;
    o.m_in = 80;
    DenseQp qp = MakeRandomQp(55, o);
    qp.C.row(0) = qp.A.row(3);
    qp.lb(0) = qp.b(3) + 0.5;
    qp.ub(0) = kInf;
    QpSolver solver(o.n, o.m_eq, o.m_in);
    EXPECT_EQ(SolveQp(solver, qp), QpStatus::Infeasible);
  }
}

TEST(QpSolver, DegenerateAndRedundantConstraints) {
  RandomQpOptions o;
  o.n = 30;
  o.m_eq = 10;
  o.m_in = 60;
  DenseQp base = MakeRandomQp(77, o);
  // Consistent redundant equalities (a combination of two rows), duplicated inequality rows, and a
  // degenerate vertex: more than n rows active at the unconstrained-from-the-cost point.
  DenseQp qp = base;
  qp.A.conservativeResize(o.m_eq + 2, o.n);
  qp.b.conservativeResize(o.m_eq + 2);
  qp.A.row(o.m_eq) = qp.A.row(0) + 2.0 * qp.A.row(1);
  qp.b(o.m_eq) = qp.b(0) + 2.0 * qp.b(1);
  qp.A.row(o.m_eq + 1) = qp.A.row(4);
  qp.b(o.m_eq + 1) = qp.b(4);
  const int extra = 45;
  qp.C.conservativeResize(o.m_in + extra, o.n);
  qp.lb.conservativeResize(o.m_in + extra);
  qp.ub.conservativeResize(o.m_in + extra);
  for (int k = 0; k < 15; ++k) {  // duplicates (some scaled)
    qp.C.row(o.m_in + k) = (1.0 + k % 3) * qp.C.row(k);
    qp.lb(o.m_in + k) = (1.0 + k % 3) * qp.lb(k);
    qp.ub(o.m_in + k) = (1.0 + k % 3) * qp.ub(k);
  }
  // 30 rows through one point xd that the cost pulls beyond: degenerate at the optimum.
  std::mt19937_64 rng(78);
  std::normal_distribution<double> normal;
  QpSolver first(o.n, o.m_eq, o.m_in);
  ASSERT_EQ(SolveQp(first, base), QpStatus::Optimal);
  const Eigen::VectorXd xd = first.result().x.head(o.n);
  for (int k = 15; k < extra; ++k) {
    Eigen::VectorXd c(o.n);
    for (int j = 0; j < o.n; ++j) c(j) = normal(rng);
    qp.C.row(o.m_in + k) = c.transpose();
    qp.lb(o.m_in + k) = -kInf;
    qp.ub(o.m_in + k) = c.dot(xd) + 1.0;  // inactive
    if (k < 20) qp.ub(o.m_in + k) = c.dot(xd);  // weakly active at xd
  }
  QpSolver solver(o.n, o.m_eq + 2, o.m_in + extra);
  ASSERT_EQ(SolveQp(solver, qp), QpStatus::Optimal);
  ExpectKkt(qp, solver.result(), 1e-9);
  const test::IpoptQpResult ref = test::SolveWithIpopt(qp.H, qp.g, qp.A, qp.b, qp.C, qp.lb, qp.ub);
  ASSERT_TRUE(ref.ok);
  EXPECT_LE((solver.result().x.head(o.n) - ref.x).lpNorm<Eigen::Infinity>(), 1e-6);
  // The feasible set is unchanged by the redundant rows except the weakly active ones through xd: xd stays
  // optimal.
  EXPECT_LE((solver.result().x.head(o.n) - xd).lpNorm<Eigen::Infinity>(), 1e-8);
}

TEST(QpSolver, WarmStartSameAnswerFewerIterations) {
  int cold_total = 0, warm_total = 0;
  for (int trial = 0; trial < 10; ++trial) {
    DenseQp qp = MakeWbcLikeQp(5000 + trial);
    const int n = static_cast<int>(qp.g.size());
    const int meq = static_cast<int>(qp.b.size()), min = static_cast<int>(qp.lb.size());
    QpSettings warm_settings;
    warm_settings.warm_start = true;
    QpSolver warm(n, meq, min, warm_settings);
    QpSolver cold(n, meq, min);
    ASSERT_EQ(SolveQp(warm, qp), QpStatus::Optimal);
    // Next control cycle: slightly different references.
    std::mt19937_64 rng(6000 + trial);
    std::normal_distribution<double> normal(0.0, 0.01);
    for (int k = 0; k < n; ++k) qp.g(k) *= 1.0 + normal(rng);
    ASSERT_EQ(SolveQp(cold, qp), QpStatus::Optimal);
    ASSERT_EQ(SolveQp(warm, qp), QpStatus::Optimal);
    EXPECT_LE((cold.result().x.head(n) - warm.result().x.head(n)).lpNorm<Eigen::Infinity>(),
              1e-9 * (1.0 + cold.result().x.head(n).lpNorm<Eigen::Infinity>()));
    EXPECT_LE(warm.result().iterations, cold.result().iterations);
    cold_total += cold.result().iterations;
    warm_total += warm.result().iterations;
    ExpectKkt(qp, warm.result(), 1e-7);
  }
  std::printf("warm start: %d cold vs %d warm iterations over 10 problems\n", cold_total, warm_total);
  EXPECT_LT(warm_total, cold_total / 2) << "cold " << cold_total << " warm " << warm_total;
}

TEST(QpSolver, WarmStartFromWrongGuessStillOptimal) {
  RandomQpOptions o;
  o.n = 40;
  o.m_eq = 20;
  o.m_in = 90;
  const DenseQp qp = MakeRandomQp(91, o);
  QpSolver cold(o.n, o.m_eq, o.m_in);
  ASSERT_EQ(SolveQp(cold, qp), QpStatus::Optimal);
  QpSolver guessed(o.n, o.m_eq, o.m_in);
  Eigen::VectorXi guess = Eigen::VectorXi::Zero(o.m_in);
  for (int i = 0; i < o.m_in; i += 3) guess(i) = (i % 2) ? 1 : -1;  // mostly wrong rows and sides
  guessed.SetActiveSetGuess(guess);
  ASSERT_EQ(SolveQp(guessed, qp), QpStatus::Optimal);
  EXPECT_LE((cold.result().x.head(o.n) - guessed.result().x.head(o.n)).lpNorm<Eigen::Infinity>(), 1e-9);
  ExpectKkt(qp, guessed.result(), 1e-9);
}

TEST(QpSolver, SemidefiniteHessianNeedsRegularisation) {
  // min -x0 - x1 (H = diag(1, 0)) over the box [-1, 2]^2: x = (1, 2) with exact arithmetic in x0.
  DenseQp qp;
  qp.H = Eigen::Matrix2d::Zero();
  qp.H(0, 0) = 1.0;
  qp.g = Eigen::Vector2d(-1.0, -1.0);
  qp.A.resize(0, 2);
  qp.b.resize(0);
  qp.C = Eigen::Matrix2d::Identity();
  qp.lb = Eigen::Vector2d::Constant(-1.0);
  qp.ub = Eigen::Vector2d::Constant(2.0);
  QpSolver plain(2, 0, 2);
  EXPECT_EQ(SolveQp(plain, qp), QpStatus::NumericalFailure);
  QpSettings s;
  s.regularization = 1e-8;
  QpSolver reg(2, 0, 2, s);
  ASSERT_EQ(SolveQp(reg, qp), QpStatus::Optimal);
  EXPECT_NEAR(reg.result().x(0), 1.0, 1e-7);
  EXPECT_NEAR(reg.result().x(1), 2.0, 1e-12);
  EXPECT_EQ(reg.result().in_state(1), -1);
}

TEST(QpSolver, RejectsInvalidInput) {
  const DenseQp good = MakeRandomQp(5, RandomQpOptions{10, 3, 12});
  QpSolver solver(10, 3, 12);
  ASSERT_EQ(SolveQp(solver, good), QpStatus::Optimal);
  {
    DenseQp qp = good;
    qp.H(4, 2) = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(SolveQp(solver, qp), QpStatus::InvalidInput);
  }
  {
    DenseQp qp = good;
    qp.g(1) = kInf;
    EXPECT_EQ(SolveQp(solver, qp), QpStatus::InvalidInput);
  }
  {
    DenseQp qp = good;
    qp.lb(3) = qp.ub(3) + 1.0;
    EXPECT_EQ(SolveQp(solver, qp), QpStatus::InvalidInput);
  }
  {
    DenseQp qp = good;
    qp.C(0, 0) = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(SolveQp(solver, qp), QpStatus::InvalidInput);
  }
  {
    const DenseQp big = MakeRandomQp(6, RandomQpOptions{11, 3, 12});
    EXPECT_EQ(SolveQp(solver, big), QpStatus::InvalidInput);
  }
  {
    DenseQp qp = good;
    qp.b.resize(2);
    EXPECT_EQ(SolveQp(solver, qp), QpStatus::InvalidInput);
  }
  EXPECT_EQ(SolveQp(solver, good), QpStatus::Optimal);  // usable again after a rejected call
  EXPECT_THROW(QpSolver(0, 1, 1), std::invalid_argument);
  EXPECT_THROW(QpSolver(3, -1, 1), std::invalid_argument);
}

TEST(QpSolver, MaxIterationsGuard) {
  RandomQpOptions o;
  o.n = 40;
  o.m_eq = 5;
  o.m_in = 100;
  const DenseQp qp = MakeRandomQp(12, o);
  QpSettings s;
  s.max_iterations = 3;
  QpSolver solver(o.n, o.m_eq, o.m_in, s);
  ASSERT_EQ(SolveQp(solver, qp), QpStatus::MaxIterations);
  EXPECT_EQ(solver.result().iterations, 3);
  solver.settings().max_iterations = 500;
  EXPECT_EQ(SolveQp(solver, qp), QpStatus::Optimal);
  EXPECT_GT(solver.result().iterations, 3);
}

TEST(QpSolver, SolveDoesNotAllocate) {
  const DenseQp qp = MakeWbcLikeQp(8000);
  const int n = static_cast<int>(qp.g.size());
  QpSettings s;
  s.warm_start = true;
  QpSolver solver(n + 6, static_cast<int>(qp.b.size()) + 2, static_cast<int>(qp.lb.size()) + 4, s);
  // A smaller problem inside the capacity, passed as blocks of larger matrices.
  const DenseQp rnd = MakeRandomQp(8001, RandomQpOptions{n, 10, 40});
  Eigen::MatrixXd Hbig = Eigen::MatrixXd::Zero(n + 6, n + 6);
  Hbig.topLeftCorner(n, n) = rnd.H;
  alma::testing::StartCountingAllocations();
  const QpStatus s1 = solver.Solve(qp.H, qp.g, qp.A, qp.b, qp.C, qp.lb, qp.ub);   // cold (sizes new)
  const QpStatus s2 = solver.Solve(qp.H, qp.g, qp.A, qp.b, qp.C, qp.lb, qp.ub);   // warm
  const QpStatus s3 = solver.Solve(Hbig.topLeftCorner(n, n), rnd.g, rnd.A, rnd.b, rnd.C, rnd.lb, rnd.ub);
  const std::size_t allocations = alma::testing::StopCountingAllocations();
  EXPECT_EQ(s1, QpStatus::Optimal);
  EXPECT_EQ(s2, QpStatus::Optimal);
  EXPECT_EQ(s3, QpStatus::Optimal);
  EXPECT_EQ(allocations, 0u);
  // The counter does count: a vector allocation is seen.
  alma::testing::StartCountingAllocations();
  Eigen::VectorXd v(100);
  v.setZero();
  EXPECT_GT(alma::testing::StopCountingAllocations(), 0u);
  EXPECT_EQ(v.sum(), 0.0);
}

}  // namespace
}  // namespace alma::wbc
