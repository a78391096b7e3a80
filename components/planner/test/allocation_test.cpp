// The problem's evaluations inside solver iterations allocate nothing once constructed: global operator new is
// replaced in this test binary and counted around EvaluateStage / LinearizeStage / terminal calls.
#include "alma/planner/contact_implicit_problem.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#pragma GCC diagnostic ignored "-Wmismatched-new-delete"  // malloc/free behind the replaced new/delete

namespace {
std::atomic<long> g_allocations{0};
}
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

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
  const long before = g_allocations.load();
  for (int k = 0; k < d.nodes; ++k) {
    ASSERT_TRUE(p.LinearizeStage(k, x, u, 0, a));
    ASSERT_TRUE(p.EvaluateStage(k, x, u, 0, a));
  }
  ASSERT_TRUE(p.LinearizeTerminal(x, 0, t));
  ASSERT_TRUE(p.EvaluateTerminal(x, 0, t));
  EXPECT_EQ(g_allocations.load() - before, 0);
}

TEST(PlannerAllocation, CounterWorks) {
  const long before = g_allocations.load();
  auto* v = new Eigen::VectorXd(100);
  delete v;
  EXPECT_GT(g_allocations.load(), before);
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
