// Tests of the hierarchical QP: an analytic 3-level stack, strict priorities, a sequence of Ipopt problems with
// explicit equality / slack constraints as reference, the weighted mode, input checks and zero allocations.
#include "alma/wbc/hierarchical_qp.hpp"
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

// Level 0: x0 + x1 = 1, hard x2 <= -1.  Level 1: x0 = 2, soft x1 >= 0.  Level 2: x = 0.
// Level 1 optimum: min (x0 - 2)^2 + w^2 with w >= x0 - 1 -> x0 = 1.5, w = 0.5; level 2 fixes x2 = -1.
HierarchicalQp MakeAnalyticStack() {
  HierarchicalQp hqp(3, {{"eom", 0, 1, 0}, {"limit", 0, 0, 1, 1.0, true}, {"track", 1, 1, 1}, {"reg", 2, 3, 0}});
  HqpTask& eom = hqp.task(0);
  eom.SetSizes(1, 0);
  eom.A() << 1, 1, 0;
  eom.b() << 1;
  HqpTask& limit = hqp.task(1);
  limit.SetSizes(0, 1);
  limit.C() << 0, 0, 1;
  limit.d() << -1;
  HqpTask& track = hqp.task(2);
  track.SetSizes(1, 1);
  track.A() << 1, 0, 0;
  track.b() << 2;
  track.C() << 0, -1, 0;
  track.d() << 0;
  HqpTask& reg = hqp.task(3);
  reg.SetSizes(3, 0);
  reg.A().setIdentity();
  reg.b().setZero();
  return hqp;
}

TEST(HierarchicalQp, AnalyticThreeLevels) {
  HierarchicalQp hqp = MakeAnalyticStack();
  ASSERT_EQ(hqp.num_levels(), 3);
  ASSERT_EQ(hqp.Solve(), QpStatus::Optimal);
  const Eigen::Vector3d x = hqp.result().x;
  EXPECT_NEAR(x(0), 1.5, 1e-7);
  EXPECT_NEAR(x(1), -0.5, 1e-7);
  EXPECT_NEAR(x(2), -1.0, 1e-7);
  EXPECT_NEAR(hqp.result().level_cost(0), 0.0, 1e-12);
  EXPECT_NEAR(hqp.result().level_cost(1), 0.25, 1e-7);
  EXPECT_EQ(hqp.result().null_dim(0), 2);
  EXPECT_EQ(hqp.result().null_dim(1), 1);
  EXPECT_EQ(hqp.result().null_dim(2), 0);
}

TEST(HierarchicalQp, WeightedModeAnalyticAndWorseForHigherLevel) {
  HierarchicalQp hqp = MakeAnalyticStack();
  // Weighted: min (x0-2)^2 + w^2 + |x|^2 s.t. x0 + x1 = 1, x2 <= -1, w >= x0 - 1  ->  x = (1, 0, -1).
  ASSERT_EQ(hqp.Solve(HqpMode::Weighted), QpStatus::Optimal);
  const Eigen::Vector3d x = hqp.result().x;
  EXPECT_NEAR(x(0), 1.0, 1e-7);
  EXPECT_NEAR(x(1), 0.0, 1e-7);
  EXPECT_NEAR(x(2), -1.0, 1e-7);
  EXPECT_NEAR(hqp.result().level_cost(1), 0.5, 1e-7);  // > 0.25 of the strict hierarchy
}

// Random stack: level 0 equalities + hard inequalities, levels 1-2 equalities + soft inequalities, level 3
// regularisation. Total equality rows of levels 0-2 are fewer than n (independent rows for Ipopt).
struct RandomStack {
  int n = 14;
  std::vector<HqpTaskSpec> specs{{"l0_eq", 0, 3, 0},   {"l0_lim", 0, 0, 8, 1.0, true},
                                 {"l1_a", 1, 3, 3},    {"l1_b", 1, 2, 0, 4.0},
                                 {"l2", 2, 4, 3, 2.0}, {"reg", 3, 14, 0, 1e-2}};
  void Fill(HierarchicalQp& hqp, std::uint64_t seed) const {
    // l1_b asks C_l1a(0:2) x = d_l1a(0:2) + 1: a conflict inside level 1 (filled after l1_a).
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> normal;
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    const Eigen::VectorXd x0 = Eigen::VectorXd::NullaryExpr(n, [&] { return normal(rng); });
    for (int i = 0; i < hqp.num_tasks(); ++i) {
      HqpTask& t = hqp.task(i);
      t.SetSizes(t.spec().max_eq, t.spec().max_in);
      if (t.spec().name == "reg") {
        t.A().setIdentity();
        t.b().setZero();
        continue;
      }
      t.A() = Eigen::MatrixXd::NullaryExpr(t.m_eq(), n, [&] { return normal(rng); });
      t.C() = Eigen::MatrixXd::NullaryExpr(t.m_in(), n, [&] { return normal(rng); });
      if (t.spec().priority == 0) {  // consistent and feasible at x0
        t.b() = t.A() * x0;
        t.d() = t.C() * x0 + Eigen::VectorXd::NullaryExpr(t.m_in(), [&] { return 0.3 * unit(rng); });
      } else {  // conflicting targets: tight bounds that the equality targets pull through
        t.b() = 3.0 * Eigen::VectorXd::NullaryExpr(t.m_eq(), [&] { return normal(rng); });
        t.d() = t.C() * x0 - Eigen::VectorXd::NullaryExpr(t.m_in(), [&] { return unit(rng); });
      }
      if (t.spec().name == "l1_b") {
        const HqpTask& a = hqp.task(hqp.TaskIndex("l1_a"));
        t.A() = a.C().topRows(2);
        t.b() = a.d().head(2) + Eigen::VectorXd::Ones(2);
      }
    }
  }
};

TEST(HierarchicalQp, StrictPriorityLowerLevelsCannotDegradeHigherOnes) {
  const RandomStack stack;
  for (int trial = 0; trial < 10; ++trial) {
    HierarchicalQp full(stack.n, stack.specs);
    stack.Fill(full, 500 + trial);
    ASSERT_EQ(full.Solve(), QpStatus::Optimal) << trial;
    // Truncated stacks: disable every task below level p; level p's cost must not change.
    for (int p = 0; p < full.num_levels(); ++p) {
      HierarchicalQp truncated(stack.n, stack.specs);
      stack.Fill(truncated, 500 + trial);
      for (int i = 0; i < truncated.num_tasks(); ++i) {
        if (truncated.task(i).spec().priority > p) truncated.task(i).SetSizes(0, 0);
      }
      ASSERT_EQ(truncated.Solve(), QpStatus::Optimal)
          << "trial " << trial << " truncated at " << p << ": " << ToString(truncated.result().status)
          << " at level " << truncated.result().failed_level;
      for (int k = 0; k <= p; ++k) {
        EXPECT_NEAR(full.result().level_cost(k), truncated.result().level_cost(k),
                    1e-7 * (1.0 + truncated.result().level_cost(k)))
            << "trial " << trial << " level " << k << " truncated at " << p;
      }
    }
    // Level 0 is consistent: cost 0; the levels below conflict (nonzero cost).
    EXPECT_NEAR(full.result().level_cost(0), 0.0, 1e-12);
    EXPECT_GT(full.result().level_cost(1), 1e-3);
    // The weighted mode (level 0 hard) can only be worse for level 1.
    ASSERT_EQ(full.Solve(HqpMode::Weighted), QpStatus::Optimal);
    const double weighted_l1 = full.result().level_cost(1);
    ASSERT_EQ(full.Solve(), QpStatus::Optimal);
    EXPECT_GE(weighted_l1, full.result().level_cost(1) - 1e-9);
  }
}

TEST(HierarchicalQp, AgreesWithSequenceOfIpoptProblems) {
  const RandomStack stack;
  for (int trial = 0; trial < 8; ++trial) {
    HierarchicalQp hqp(stack.n, stack.specs);
    stack.Fill(hqp, 900 + trial);
    ASSERT_EQ(hqp.Solve(), QpStatus::Optimal) << trial;
    bool ipopt_ok = false;
    const Eigen::VectorXd ref = test::SolveHierarchyWithIpopt(hqp, &ipopt_ok);
    ASSERT_TRUE(ipopt_ok) << trial;
    if (trial == 0) {
      std::printf("hqp vs ipopt sequence: |dx|_inf = %.2e\n", (hqp.result().x - ref).lpNorm<Eigen::Infinity>());
    }
    EXPECT_LE((hqp.result().x - ref).lpNorm<Eigen::Infinity>(), 1e-5 * (1.0 + ref.lpNorm<Eigen::Infinity>()))
        << "trial " << trial << "\nhqp   " << hqp.result().x.transpose() << "\nipopt " << ref.transpose();
  }
  // And on the analytic stack.
  HierarchicalQp analytic = MakeAnalyticStack();
  ASSERT_EQ(analytic.Solve(), QpStatus::Optimal);
  EXPECT_LE((analytic.result().x - test::SolveHierarchyWithIpopt(analytic)).lpNorm<Eigen::Infinity>(), 1e-6);
}

TEST(HierarchicalQp, HardEqualitiesGiveTheSameAnswerWhenConsistent) {
  RandomStack soft_stack;
  RandomStack hard_stack;
  hard_stack.specs[0].hard_equalities = true;  // l0_eq is consistent: eliminating it changes nothing
  for (int trial = 0; trial < 6; ++trial) {
    HierarchicalQp soft(soft_stack.n, soft_stack.specs);
    HierarchicalQp hard(hard_stack.n, hard_stack.specs);
    soft_stack.Fill(soft, 700 + trial);
    hard_stack.Fill(hard, 700 + trial);
    ASSERT_EQ(soft.Solve(), QpStatus::Optimal);
    ASSERT_EQ(hard.Solve(), QpStatus::Optimal);
    EXPECT_LE((soft.result().x - hard.result().x).lpNorm<Eigen::Infinity>(), 1e-6) << trial;
    for (int p = 0; p < soft.num_levels(); ++p) {
      EXPECT_NEAR(soft.result().level_cost(p), hard.result().level_cost(p), 1e-7 * (1 + soft.result().level_cost(p)));
    }
    ASSERT_EQ(hard.Solve(HqpMode::Weighted), QpStatus::Optimal);
  }
  // Inconsistent hard rows: x0 = 1 and x0 = 2.
  HierarchicalQp bad(2, {{"a", 0, 2, 0, 1.0, false, true}, {"b", 1, 2, 0}});
  bad.task(0).SetSizes(2, 0);
  bad.task(0).A() << 1, 0, 1, 0;
  bad.task(0).b() << 1, 2;
  bad.task(1).SetSizes(2, 0);
  bad.task(1).A().setIdentity();
  bad.task(1).b().setZero();
  EXPECT_EQ(bad.Solve(), QpStatus::Infeasible);
  EXPECT_EQ(bad.result().failed_level, 0);
  bad.task(0).b() << 1, 1;  // redundant but consistent
  ASSERT_EQ(bad.Solve(), QpStatus::Optimal);
  EXPECT_NEAR(bad.result().x(0), 1.0, 1e-12);
  EXPECT_NEAR(bad.result().x(1), 0.0, 1e-9);
}

TEST(HierarchicalQp, HardInfeasibleLevelIsReported) {
  HierarchicalQp hqp(2, {{"a", 0, 0, 2, 1.0, true}, {"b", 1, 2, 0}});
  hqp.task(0).SetSizes(0, 2);
  hqp.task(0).C() << 1, 0, -1, 0;  // x0 <= -1 and -x0 <= -1 (x0 >= 1)
  hqp.task(0).d() << -1, -1;
  hqp.task(1).SetSizes(2, 0);
  hqp.task(1).A().setIdentity();
  hqp.task(1).b().setZero();
  EXPECT_EQ(hqp.Solve(), QpStatus::Infeasible);
  EXPECT_EQ(hqp.result().failed_level, 0);
  // The same rows as soft inequalities: a compromise x0 = 0 with slacks 1.
  HierarchicalQp soft(2, {{"a", 0, 0, 2}, {"b", 1, 2, 0}});
  soft.task(0).SetSizes(0, 2);
  soft.task(0).C() << 1, 0, -1, 0;
  soft.task(0).d() << -1, -1;
  soft.task(1).SetSizes(2, 0);
  soft.task(1).A().setIdentity();
  soft.task(1).b() << 3, 4;
  ASSERT_EQ(soft.Solve(), QpStatus::Optimal);
  EXPECT_NEAR(soft.result().x(0), 0.0, 1e-7);
  EXPECT_NEAR(soft.result().x(1), 4.0, 1e-7);
  EXPECT_NEAR(soft.result().level_cost(0), 1.0, 1e-6);
}

TEST(HierarchicalQp, RejectsBadInputAndConfig) {
  HierarchicalQp hqp = MakeAnalyticStack();
  hqp.task(2).A()(0, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(hqp.Solve(), QpStatus::InvalidInput);
  EXPECT_EQ(hqp.result().invalid_task, 2);
  hqp.task(2).A()(0, 1) = 0.0;
  EXPECT_EQ(hqp.Solve(), QpStatus::Optimal);
  EXPECT_FALSE(hqp.task(0).SetSizes(2, 0));  // capacity is 1 row
  EXPECT_EQ(hqp.Solve(), QpStatus::InvalidInput);
  EXPECT_EQ(hqp.result().invalid_task, 0);
  EXPECT_THROW(HierarchicalQp(0, {{"a", 0, 1, 0}}), std::invalid_argument);
  EXPECT_THROW(HierarchicalQp(2, {}), std::invalid_argument);
  EXPECT_THROW(HierarchicalQp(2, {{"a", 0, 1, 0}, {"a", 1, 1, 0}}), std::invalid_argument);
  EXPECT_THROW(HierarchicalQp(2, {{"a", 0, 1, 0, -1.0}}), std::invalid_argument);
  EXPECT_THROW(hqp.TaskIndex("nope"), std::invalid_argument);
  EXPECT_EQ(hqp.TaskIndex("track"), 2);
}

TEST(HierarchicalQp, SolveDoesNotAllocate) {
  const RandomStack stack;
  HierarchicalQp hqp(stack.n, stack.specs);
  stack.Fill(hqp, 77);
  ASSERT_EQ(hqp.Solve(), QpStatus::Optimal);
  stack.Fill(hqp, 78);  // new data (Fill itself allocates temporaries: outside the window)
  alma::testing::StartCountingAllocations();
  const QpStatus a = hqp.Solve();
  const QpStatus b = hqp.Solve(HqpMode::Weighted);
  const QpStatus c = hqp.Solve();
  const std::size_t count = alma::testing::StopCountingAllocations();
  EXPECT_EQ(a, QpStatus::Optimal);
  EXPECT_EQ(b, QpStatus::Optimal);
  EXPECT_EQ(c, QpStatus::Optimal);
  EXPECT_EQ(count, 0u);
}

}  // namespace
}  // namespace alma::wbc
