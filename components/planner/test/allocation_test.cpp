// The problem's evaluations inside solver iterations allocate nothing once constructed: heap allocations of the
// process are counted (alma/testing/allocation_counter.hpp) around EvaluateStage / LinearizeStage / terminal calls.
#include "alma/planner/contact_implicit_problem.hpp"
#include "alma/testing/allocation_counter.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

namespace alma::planner {
namespace {

void ExpectNoAllocations(PlannerConfig config) {
  ContactImplicitProblem p(test::AlmaC(), config);
  const auto d = p.Dimensions();
  ocp::StageApproximation a;
  test::Allocate(d, a);
  ocp::TerminalApproximation t;
  t.q.setZero(d.nx);
  t.Q.setZero(d.nx, d.nx);
  const Eigen::VectorXd x = p.InitialState();
  Eigen::VectorXd u = p.StaticInput(0.0);
  u.setConstant(0.3);
  ASSERT_TRUE(p.LinearizeStage(1, x, u, 0, a));  // warm-up (first-touch of workspaces)
  alma::testing::StartCountingAllocations();
  for (int k = 0; k < d.nodes; ++k) {
    ASSERT_TRUE(p.LinearizeStage(k, x, u, 0, a));
    ASSERT_TRUE(p.EvaluateStage(k, x, u, 0, a));
  }
  ASSERT_TRUE(p.LinearizeTerminal(x, 0, t));
  ASSERT_TRUE(p.EvaluateTerminal(x, 0, t));
  EXPECT_EQ(alma::testing::StopCountingAllocations(), 0u);
}

TEST(PlannerAllocation, CounterWorks) {
  alma::testing::StartCountingAllocations();
  auto* v = new Eigen::VectorXd(100);
  delete v;
  EXPECT_GT(alma::testing::StopCountingAllocations(), 0u);
}

TEST(PlannerAllocation, DoorStanceWithEndEffectorCost) {
  PlannerConfig c = test::DoorConfig({"ARM_EE", "ARM_ELBOW"}, 1);
  c.weights.alpha = {1.0, 1.0, 1.0};
  ExpectNoAllocations(c);
}

TEST(PlannerAllocation, TwoDoorsTrotAndBallMultiPhase) {
  PlannerConfig c = test::DoorConfig({"ARM_EE", "LF_FOOT"}, 2);
  c.gait = "trot";
  ExpectNoAllocations(c);
  PlannerConfig b;
  b.urdf_path = test::AlmaCUrdf();
  b.objects.push_back(test::Ball("ball"));
  b.contact_model = ContactModel::kMultiPhase;
  b.horizon = 0.5;
  b.dt = 0.05;
  ExpectNoAllocations(b);
}

}  // namespace
}  // namespace alma::planner
