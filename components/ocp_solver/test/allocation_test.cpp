// Solver iterations are allocation-free: heap allocations are counted (alma/testing/allocation_counter.hpp) and the
// allocations across Solve() calls after the first are counted (all threads).
#include "alma/ocp_solver/lq_problem.hpp"
#include "alma/ocp_solver/slq_solver.hpp"
#include "unicycle.hpp"

#include <gtest/gtest.h>

#include "alma/testing/allocation_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <new>



namespace alma::ocp {
namespace {


TEST(Allocation, CounterWorks) {
  alma::testing::StartCountingAllocations();
  auto* v = new VectorXd(100);
  delete v;
  EXPECT_GT(alma::testing::StopCountingAllocations(), 0u);
}

class AllocationFree : public ::testing::TestWithParam<std::tuple<InequalityMethod, int, bool>> {};

TEST_P(AllocationFree, UnicycleSolvesAllocateNothing) {
  const auto [method, threads, rti] = GetParam();
  test::UnicycleProblem problem;
  SolverSettings s;
  s.inequality_method = method;
  s.threads = threads;
  s.real_time_iteration = rti;
  s.rti_iterations = 2;
  s.max_iterations = 30;
  s.al_penalty = 1000;
  SlqSolver solver(problem, s);
  const VectorXd x0 = VectorXd::Zero(3);
  solver.Solve(0.0, x0);
  VectorXd x1 = VectorXd::Constant(3, 0.01);
  alma::testing::StartCountingAllocations();
  for (int i = 0; i < 3; ++i) {
    solver.Solve(0.0, x0);
    solver.ShiftSolution(1);
    solver.Solve(0.1, x1);  // shifted, infeasible nominal: defect path
  }
  EXPECT_EQ(static_cast<long>(alma::testing::StopCountingAllocations()), 0);
}

INSTANTIATE_TEST_SUITE_P(
    Settings, AllocationFree,
    ::testing::Combine(::testing::Values(InequalityMethod::kRelaxedBarrier, InequalityMethod::kAugmentedLagrangian),
                       ::testing::Values(1, 2), ::testing::Bool()));

TEST(AllocationFree, LqWithEqualitiesAtPlannerSize) {
  // Planner-sized stages with projected equalities (Householder QR, null-space Riccati in preallocated storage).
  LqProblem problem = LqProblem::Random(32, 35, 10, 12, 3);
  SolverSettings s;
  s.real_time_iteration = true;
  s.threads = 2;
  SlqSolver solver(problem, s);
  const VectorXd x0 = VectorXd::Constant(32, 0.1);
  solver.Solve(0.0, x0);
  alma::testing::StartCountingAllocations();
  for (int i = 0; i < 3; ++i) solver.Solve(0.0, x0);
  EXPECT_EQ(static_cast<long>(alma::testing::StopCountingAllocations()), 0);
}

}  // namespace
}  // namespace alma::ocp
