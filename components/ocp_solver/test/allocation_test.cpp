// Solver iterations are allocation-free: global operator new is replaced in this test binary and the
// allocations across Solve() calls after the first are counted (all threads).
#include "alma/ocp_solver/lq_problem.hpp"
#include "alma/ocp_solver/slq_solver.hpp"
#include "unicycle.hpp"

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

namespace alma::ocp {
namespace {

long Allocations() { return g_allocations.load(); }

TEST(Allocation, CounterWorks) {
  const long before = Allocations();
  auto* v = new VectorXd(100);
  delete v;
  EXPECT_GT(Allocations(), before);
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
  const long before = Allocations();
  for (int i = 0; i < 3; ++i) {
    solver.Solve(0.0, x0);
    solver.ShiftSolution(1);
    solver.Solve(0.1, x1);  // shifted, infeasible nominal: defect path
  }
  EXPECT_EQ(Allocations() - before, 0);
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
  const long before = Allocations();
  for (int i = 0; i < 3; ++i) solver.Solve(0.0, x0);
  EXPECT_EQ(Allocations() - before, 0);
}

}  // namespace
}  // namespace alma::ocp
