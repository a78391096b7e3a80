// The hot paths allocate nothing once Data / CentroidalKinematics are constructed: a replaced global
// operator new counts heap allocations around the calls.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "alma/model/autodiff.hpp"
#include "alma/model/centroidal_kinematics.hpp"
#include "alma/model/derivatives.hpp"
#include "test_util.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, std::align_val_t al) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t a = static_cast<std::size_t>(al);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t al) { return operator new(size, al); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace alma::model::test {
namespace {

TEST(ModelAllocation, CounterWorks) {
  const long before = g_allocations.load();
  auto* p = new std::vector<int>(100);
  delete p;
  EXPECT_GE(g_allocations.load() - before, 2);
}

TEST(ModelAllocation, HotPathsAllocateNothing) {
  const Model m = Model::FromUrdfFile(AlmaCUrdf(), ModelOptions::AlmaC());
  Data<double> d(m);
  CentroidalKinematics ck(m, DefaultContactFrames(m));
  auto out = ck.MakeOutput();
  std::mt19937 rng(3);
  const Eigen::VectorXd q = RandomConfiguration(m, rng);
  const Eigen::VectorXd v = RandomVelocity(m, rng);
  const Eigen::VectorXd a = RandomVelocity(m, rng);
  Matrix6X<double> J(6, m.nv());
  const int foot = m.FrameIndex("LF_FOOT");
  // Warm-up (nothing lazily allocated either, but keep the measurement to steady state).
  ForwardDynamics(m, d, q, v, a);
  ck.Compute(q, v, out);

  const long before = g_allocations.load();
  for (int rep = 0; rep < 3; ++rep) {
    ForwardKinematics(m, d, q, v);
    for (int f = 0; f < static_cast<int>(m.frames().size()); ++f) FrameJacobian(m, d, f, J);
    volatile double sink = FrameVelocity(m, d, foot)[0] + FrameClassicalAccelerationBias(m, d, foot)[0];
    (void)sink;
    CentroidalMomentumMatrix(m, d, q);
    CenterOfMass(m, d, q);
    Crba(m, d, q);
    Rnea(m, d, q, v, a);
    NonlinearEffects(m, d, q, v);
    Gravity(m, d, q);
    ForwardDynamics(m, d, q, v, a);
    ck.Compute(q, v, out);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
}

TEST(ModelAllocation, AutoDiffPathsAllocateNothing) {
  const Model m = Model::FromUrdfFile(AlmaCUrdf(), ModelOptions::AlmaC());
  const int nv = m.nv();
  Data<AdScalar> d(m);
  std::mt19937 rng(4);
  const Eigen::VectorXd q0 = RandomConfiguration(m, rng);
  VectorX<AdScalar> qc(m.nq()), dq(nv), q(m.nq()), v(nv), a(nv);
  for (int k = 0; k < m.nq(); ++k) qc[k] = AdScalar(q0[k], AdDerivative::Zero(nv));
  for (int k = 0; k < nv; ++k) {
    dq[k] = AdScalar(0.0, AdDerivative::Unit(nv, k));
    v[k] = AdScalar(0.1 * k, AdDerivative::Zero(nv));
    a[k] = AdScalar(-0.2 * k, AdDerivative::Zero(nv));
  }
  Integrate(m, qc, dq, q);
  Rnea(m, d, q, v, a);
  RneaDerivatives rd(m);
  const Eigen::VectorXd vd = RandomVelocity(m, rng), ad = RandomVelocity(m, rng);
  rd.Compute(q0, vd, ad);
  const long before = g_allocations.load();
  rd.Compute(q0, vd, ad);
  Integrate(m, qc, dq, q);
  ForwardKinematics(m, d, q, v);
  CentroidalMomentumMatrix(m, d, q);
  Crba(m, d, q);
  Rnea(m, d, q, v, a);
  EXPECT_EQ(g_allocations.load() - before, 0);
}

}  // namespace
}  // namespace alma::model::test
