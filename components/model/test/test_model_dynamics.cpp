// Kinematics and dynamics: analytic double pendulum, invariants, and every derivative against central finite
// differences on q (+) dq (the library itself never uses finite differences).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "alma/model/autodiff.hpp"
#include "alma/model/centroidal_kinematics.hpp"
#include "alma/model/derivatives.hpp"
#include "alma/model/static_torques.hpp"
#include "test_util.hpp"

namespace alma::model::test {
namespace {

struct Case {
  std::string name;
  std::string path;
  ModelOptions options;
};

std::vector<Case> Cases() {
  std::vector<Case> cases = {
      {"alma_c", AlmaCUrdf(), ModelOptions::AlmaC()},
      {"serial_arm_fixed", Fixture("serial_arm.urdf"), ModelOptions{false, {}}},
      {"serial_arm_floating", Fixture("serial_arm.urdf"), ModelOptions{true, {}}},
      {"double_pendulum", Fixture("double_pendulum.urdf"), ModelOptions{false, {}}},
  };
  if (HaveAnymal()) cases.push_back({"anymal_c", AnymalUrdf(), ModelOptions{}});
  return cases;
}

TEST(DoublePendulum, MatchesTheAnalyticModel) {
  const Model m = Model::FromUrdfFile(Fixture("double_pendulum.urdf"), ModelOptions{false, {}});
  Data<double> d(m);
  const double m1 = 2.0, m2 = 1.5, l1 = 0.5, c1 = 0.3, c2 = 0.25, I1 = 0.05, I2 = 0.03, g = 9.81;
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng);
    const Eigen::VectorXd v = RandomVelocity(m, rng, 3.0);
    const double s2 = std::sin(q[1]), co2 = std::cos(q[1]);
    Eigen::Matrix2d M;
    M(0, 0) = I1 + I2 + m1 * c1 * c1 + m2 * (l1 * l1 + c2 * c2 + 2 * l1 * c2 * co2);
    M(0, 1) = M(1, 0) = I2 + m2 * (c2 * c2 + l1 * c2 * co2);
    M(1, 1) = I2 + m2 * c2 * c2;
    const double hc = m2 * l1 * c2 * s2;
    Eigen::Vector2d grav(m1 * g * c1 * std::sin(q[0]) + m2 * g * (l1 * std::sin(q[0]) + c2 * std::sin(q[0] + q[1])),
                         m2 * g * c2 * std::sin(q[0] + q[1]));
    Eigen::Vector2d b(-hc * (2 * v[0] * v[1] + v[1] * v[1]) + grav[0], hc * v[0] * v[0] + grav[1]);
    EXPECT_LT((Crba(m, d, q) - M).norm(), 1e-12);
    EXPECT_LT((NonlinearEffects(m, d, q, v) - b).norm(), 1e-12);
    EXPECT_LT((Gravity(m, d, q) - grav).norm(), 1e-12);
    const Eigen::VectorXd tau = Eigen::Vector2d(0.3, -1.1);
    EXPECT_LT((ForwardDynamics(m, d, q, v, tau) - M.inverse() * (tau - b)).norm(), 1e-10);
    // Tip position.
    CenterOfMass(m, d, q);
    const Eigen::Vector3d tip = d.frame_position[m.FrameIndex("TIP_EE")];
    EXPECT_NEAR(tip.x(), -(l1 * std::sin(q[0]) + 0.5 * std::sin(q[0] + q[1])), 1e-12);
    EXPECT_NEAR(tip.z(), -(l1 * std::cos(q[0]) + 0.5 * std::cos(q[0] + q[1])), 1e-12);
  }
}

class ModelInvariants : public ::testing::TestWithParam<Case> {};

TEST_P(ModelInvariants, MassMatrixSymmetricPositiveDefiniteAndRneaConsistent) {
  const Case& c = GetParam();
  const Model m = Model::FromUrdfFile(c.path, c.options);
  Data<double> d(m);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng);
    const Eigen::VectorXd v = RandomVelocity(m, rng, 2.0);
    const Eigen::VectorXd a = RandomVelocity(m, rng, 5.0);
    const Eigen::MatrixXd M = Crba(m, d, q);
    EXPECT_LT((M - M.transpose()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues().minCoeff(), 0.0);
    const Eigen::VectorXd b = NonlinearEffects(m, d, q, v);
    const Eigen::VectorXd tau = Rnea(m, d, q, v, a);
    EXPECT_LT(RelError(tau, M * a + b), 1e-11);
    const Eigen::VectorXd vd = ForwardDynamics(m, d, q, v, tau);
    EXPECT_LT(RelError(vd, a), 1e-8);
  }
}

// Kinetic energy and centroidal momentum against per-link quantities computed independently: link CoM
// velocities and angular velocities by central differences of the link poses along q (+) v t.
TEST_P(ModelInvariants, MomentumAndEnergyMatchTheSumOverLinks) {
  const Case& c = GetParam();
  const Model m = Model::FromUrdfFile(c.path, c.options);
  Data<double> d(m), dp(m), dm(m);
  std::mt19937 rng(12);
  const double eps = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng);
    const Eigen::VectorXd v = RandomVelocity(m, rng, 2.0);
    ForwardKinematics(m, dp, Plus(m, q, eps * v));
    ForwardKinematics(m, dm, Plus(m, q, -eps * v));
    const Eigen::MatrixXd A = CentroidalMomentumMatrix(m, d, q);
    const Eigen::Vector3d com = d.com;
    Eigen::Matrix<double, 6, 1> h = Eigen::Matrix<double, 6, 1>::Zero();
    double T = 0.0;
    for (int i = 0; i < m.num_bodies(); ++i) {
      const Body& b = m.bodies()[i];
      auto link_com = [&](const Data<double>& x) { return Eigen::Vector3d(x.body_position[i] + x.body_rotation[i] * b.com); };
      const Eigen::Vector3d cdot = (link_com(dp) - link_com(dm)) / (2 * eps);
      const Eigen::Vector3d w = Log(dp.body_rotation[i] * dm.body_rotation[i].transpose()) / (2 * eps);
      const Eigen::Matrix3d Iw = d.body_rotation[i] * b.inertia * d.body_rotation[i].transpose();
      h.head<3>() += b.mass * cdot;
      h.tail<3>() += (link_com(d) - com).cross(b.mass * cdot) + Iw * w;
      T += 0.5 * b.mass * cdot.squaredNorm() + 0.5 * w.dot(Iw * w);
    }
    EXPECT_LT(RelError(A * v, h), 1e-7) << c.name;
    EXPECT_NEAR(0.5 * v.dot(Crba(m, d, q) * v), T, 1e-7 * std::max(1.0, T)) << c.name;
  }
}

// Gravity is the gradient of the potential energy -m g . r_IG on the tangent space.
TEST_P(ModelInvariants, GravityIsThePotentialGradient) {
  const Case& c = GetParam();
  const Model m = Model::FromUrdfFile(c.path, c.options);
  Data<double> d(m), dfd(m);
  std::mt19937 rng(13);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng);
    const Eigen::MatrixXd dV = TangentFiniteDifference(m, q, [&](const Eigen::VectorXd& x) {
      Eigen::VectorXd V(1);
      V[0] = -m.total_mass() * m.gravity().dot(CenterOfMass(m, dfd, x));
      return V;
    });
    EXPECT_LT(RelError(Gravity(m, d, q), dV.transpose()), 1e-7) << c.name;
  }
}

TEST_P(ModelInvariants, CentroidalBaseBlockIsInvertible) {
  const Case& c = GetParam();
  const Model m = Model::FromUrdfFile(c.path, c.options);
  if (!m.floating_base()) GTEST_SKIP() << "fixed base";
  Data<double> d(m);
  std::mt19937 rng(14);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng);
    const Eigen::MatrixXd Ab = CentroidalMomentumMatrix(m, d, q).leftCols(6);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Ab);
    EXPECT_GT(svd.singularValues().minCoeff(), 1e-3) << c.name;
    // A_b = [[m 1, m [r_IB - r_IG]x], [0, I_G]]: its linear rows only depend on the mass and the CoM.
    const Eigen::Matrix3d lin = Ab.topLeftCorner(3, 3);
    EXPECT_LT((lin - m.total_mass() * Eigen::Matrix3d::Identity()).norm(), 1e-10);
    EXPECT_LT(Ab.bottomLeftCorner(3, 3).norm(), 1e-9);
  }
}

TEST_P(ModelInvariants, FrameJacobiansVelocitiesAndBiasesMatchFiniteDifferences) {
  const Case& c = GetParam();
  const Model m = Model::FromUrdfFile(c.path, c.options);
  Data<double> d(m), dfd(m);
  std::mt19937 rng(15);
  Matrix6X<double> J(6, m.nv()), Jp(6, m.nv()), Jm(6, m.nv());
  const double eps = 1e-6;
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng);
    const Eigen::VectorXd v = RandomVelocity(m, rng, 2.0);
    ForwardKinematics(m, d, q, v);
    for (int f = 0; f < static_cast<int>(m.frames().size()); ++f) {
      FrameJacobian(m, d, f, J);
      const Eigen::Matrix3d R0 = d.frame_rotation[f];
      const Eigen::MatrixXd Jfd = TangentFiniteDifference(m, q, [&](const Eigen::VectorXd& x) {
        ForwardKinematics(m, dfd, x);
        Eigen::Matrix<double, 6, 1> out;
        out.head<3>() = dfd.frame_position[f];
        out.tail<3>() = Log(dfd.frame_rotation[f] * R0.transpose());
        return Eigen::VectorXd(out);
      });
      EXPECT_LT(RelError(J, Jfd), 1e-7) << c.name << " frame " << m.frames()[f].name;
      EXPECT_LT(RelError(FrameVelocity(m, d, f), J * v), 1e-12);
      // Jdot v at vdot = 0: derivative of J(q(t)) v along q(t) = q (+) v t.
      ForwardKinematics(m, dfd, Plus(m, q, eps * v));
      FrameJacobian(m, dfd, f, Jp);
      ForwardKinematics(m, dfd, Plus(m, q, -eps * v));
      FrameJacobian(m, dfd, f, Jm);
      const Eigen::VectorXd jdv = (Jp - Jm) * v / (2 * eps);
      EXPECT_LT(RelError(FrameClassicalAccelerationBias(m, d, f), jdv), 1e-6) << c.name << " " << m.frames()[f].name;
    }
  }
}

TEST_P(ModelInvariants, PlannerNodeDerivativesMatchFiniteDifferences) {
  const Case& c = GetParam();
  const Model m = Model::FromUrdfFile(c.path, c.options);
  const std::vector<std::string> frames = DefaultContactFrames(m);
  CentroidalKinematics ck(m, frames);
  auto out = ck.MakeOutput();
  auto tmp = ck.MakeOutput();
  Data<double> d(m);
  std::mt19937 rng(16);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng);
    const Eigen::VectorXd v = RandomVelocity(m, rng, 2.0);
    ck.Compute(q, v, out);
    EXPECT_LT(RelError(out.A, CentroidalMomentumMatrix(m, d, q)), 1e-12);
    EXPECT_LT(RelError(out.com, d.com), 1e-12);
    EXPECT_LT(RelError(out.h, out.A * v), 1e-12);
    const Eigen::MatrixXd dh = TangentFiniteDifference(m, q, [&](const Eigen::VectorXd& x) {
      return Eigen::VectorXd(CentroidalMomentumMatrix(m, d, x) * v);
    });
    EXPECT_LT(RelError(out.dh_dq, dh), 1e-7) << c.name;
    const Eigen::MatrixXd dc = TangentFiniteDifference(m, q, [&](const Eigen::VectorXd& x) {
      return Eigen::VectorXd(CenterOfMass(m, d, x));
    });
    EXPECT_LT(RelError(out.dcom_dq, dc), 1e-7) << c.name;
    for (size_t n = 0; n < frames.size(); ++n) {
      const Eigen::MatrixXd dp = TangentFiniteDifference(m, q, [&](const Eigen::VectorXd& x) {
        ck.Compute(x, v, tmp);
        return Eigen::VectorXd(tmp.frame_position[n]);
      });
      EXPECT_LT(RelError(out.frame_jacobian[n], dp), 1e-7) << frames[n];
      const Eigen::MatrixXd dvel = TangentFiniteDifference(m, q, [&](const Eigen::VectorXd& x) {
        ck.Compute(x, v, tmp);
        return Eigen::VectorXd(tmp.frame_jacobian[n] * v);
      });
      EXPECT_LT(RelError(out.frame_dvel_dq[n], dvel), 1e-7) << c.name << " " << frames[n];
      EXPECT_LT(RelError(out.frame_velocity[n], out.frame_jacobian[n] * v), 1e-12);
      const Eigen::Matrix3d R0 = out.frame_rotation[n];
      const Eigen::MatrixXd dr = TangentFiniteDifference(m, q, [&](const Eigen::VectorXd& x) {
        ck.Compute(x, v, tmp);
        return Eigen::VectorXd(Log(tmp.frame_rotation[n] * R0.transpose()));
      });
      EXPECT_LT(RelError(out.frame_angular_jacobian[n], dr), 1e-7) << frames[n];
    }
  }
}

// The AD instantiation: seeding q (+) dq with unit tangent directions gives exact derivatives of any algorithm.
TEST_P(ModelInvariants, AutomaticDifferentiationMatchesAnalyticAndFiniteDifferences) {
  const Case& c = GetParam();
  const Model m = Model::FromUrdfFile(c.path, c.options);
  const int nv = m.nv();
  Data<AdScalar> dad(m);
  Data<double> d(m);
  std::mt19937 rng(17);
  const Eigen::VectorXd q = RandomConfiguration(m, rng);
  const Eigen::VectorXd v = RandomVelocity(m, rng, 2.0);
  const Eigen::VectorXd a = RandomVelocity(m, rng, 2.0);
  VectorX<AdScalar> dq(nv), qad(m.nq()), qc(m.nq()), vad(nv), aad(nv);
  for (int k = 0; k < nv; ++k) dq[k] = AdScalar(0.0, AdDerivative::Unit(nv, k));
  for (int k = 0; k < m.nq(); ++k) qc[k] = AdScalar(q[k], AdDerivative::Zero(nv));
  for (int k = 0; k < nv; ++k) {
    vad[k] = AdScalar(v[k], AdDerivative::Zero(nv));
    aad[k] = AdScalar(a[k], AdDerivative::Zero(nv));
  }
  Integrate(m, qc, dq, qad);
  // d(A v)/dq by AD against the analytic planner derivative.
  const Matrix6X<AdScalar>& Aad = CentroidalMomentumMatrix(m, dad, qad);
  Eigen::MatrixXd dh(6, nv);
  for (int r = 0; r < 6; ++r) {
    AdScalar hr(0.0, AdDerivative::Zero(nv));
    for (int k = 0; k < nv; ++k) hr += Aad(r, k) * v[k];
    dh.row(r) = hr.derivatives().transpose();
  }
  CentroidalKinematics ck(m, {});
  auto out = ck.MakeOutput();
  ck.Compute(q, v, out);
  EXPECT_LT(RelError(dh, out.dh_dq), 1e-10) << c.name;
  // Inverse dynamics derivative d tau / dq by AD against finite differences.
  const VectorX<AdScalar>& tau = Rnea(m, dad, qad, vad, aad);
  Eigen::MatrixXd dtau(nv, nv);
  for (int r = 0; r < nv; ++r) dtau.row(r) = tau[r].derivatives().transpose();
  const Eigen::MatrixXd dtau_fd =
      TangentFiniteDifference(m, q, [&](const Eigen::VectorXd& x) { return Eigen::VectorXd(Rnea(m, d, x, v, a)); });
  EXPECT_LT(RelError(dtau, dtau_fd), 1e-6) << c.name;
}

TEST_P(ModelInvariants, RneaDerivativesMatchFiniteDifferences) {
  const Case& c = GetParam();
  const Model m = Model::FromUrdfFile(c.path, c.options);
  RneaDerivatives rd(m);
  Data<double> d(m);
  std::mt19937 rng(19);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng);
    const Eigen::VectorXd v = RandomVelocity(m, rng, 2.0);
    const Eigen::VectorXd a = RandomVelocity(m, rng, 3.0);
    rd.Compute(q, v, a);
    EXPECT_LT(RelError(rd.tau, Rnea(m, d, q, v, a)), 1e-12);
    const Eigen::MatrixXd dq_fd =
        TangentFiniteDifference(m, q, [&](const Eigen::VectorXd& x) { return Eigen::VectorXd(Rnea(m, d, x, v, a)); });
    EXPECT_LT(RelError(rd.dtau_dq, dq_fd), 1e-6) << c.name;
    Eigen::MatrixXd dv_fd(m.nv(), m.nv());
    const double eps = 1e-6;
    for (int k = 0; k < m.nv(); ++k) {
      Eigen::VectorXd vp = v, vm = v;
      vp[k] += eps;
      vm[k] -= eps;
      const Eigen::VectorXd tp = Rnea(m, d, q, vp, a);
      dv_fd.col(k) = (tp - Rnea(m, d, q, vm, a)) / (2 * eps);
    }
    EXPECT_LT(RelError(rd.dtau_dv, dv_fd), 1e-6) << c.name;
  }
}

// Static torques (planner (2.10)): tau = g(q) - sum_c J_c^T f_c on the chosen joints, analytical derivatives
// against central finite differences on q (+) dq and against -J_c^T.
TEST_P(ModelInvariants, StaticTorquesMatchGravityJacobiansAndFiniteDifferences) {
  const Case& c = GetParam();
  const Model m = Model::FromUrdfFile(c.path, c.options);
  std::vector<int> joints;
  for (int b = 1; b < m.num_bodies(); ++b)
    if (m.bodies()[b].type == JointType::kRevolute && m.bodies()[b].idx_v >= 0) joints.push_back(m.bodies()[b].idx_v);
  ASSERT_FALSE(joints.empty());
  const int nf = static_cast<int>(m.frames().size());
  const int frames[2] = {nf - 1, nf / 2};
  StaticTorques st(m, joints, 2);
  Data<double> d(m);
  Matrix6X<double> J(6, m.nv());
  std::mt19937 rng(23);
  std::normal_distribution<double> n(0.0, 20.0);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng);
    Eigen::Matrix3Xd f(3, 2);
    for (int k = 0; k < 6; ++k) f(k % 3, k / 3) = n(rng);
    auto reference = [&](const Eigen::VectorXd& x) {
      Eigen::VectorXd tau = Gravity(m, d, x);
      for (int k = 0; k < 2; ++k) {
        FrameJacobian(m, d, frames[k], J);
        tau -= J.topRows<3>().transpose() * f.col(k);
      }
      Eigen::VectorXd out(static_cast<int>(joints.size()));
      for (size_t s = 0; s < joints.size(); ++s) out[static_cast<int>(s)] = tau[joints[s]];
      return out;
    };
    st.Compute(q, frames, f);
    EXPECT_LT(RelError(st.tau, reference(q)), 1e-12) << c.name;
    EXPECT_LT(RelError(st.dtau_dq, TangentFiniteDifference(m, q, reference)), 1e-6) << c.name;
    Gravity(m, d, q);
    for (int k = 0; k < 2; ++k) {
      FrameJacobian(m, d, frames[k], J);
      for (size_t s = 0; s < joints.size(); ++s)
        EXPECT_LT((st.dtau_df.block<1, 3>(static_cast<int>(s), 3 * k) + J.block<3, 1>(0, joints[s]).transpose()).norm(),
                  1e-12) << c.name;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Models, ModelInvariants, ::testing::ValuesIn(Cases()),
                         [](const ::testing::TestParamInfo<Case>& info) { return info.param.name; });

TEST(Integrate, KeepsTheQuaternionUnitAndMatchesTheExponential) {
  const Model m = Model::FromUrdfFile(AlmaCUrdf(), ModelOptions::AlmaC());
  std::mt19937 rng(18);
  Data<double> d0(m), d1(m);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng);
    const Eigen::VectorXd dq = RandomVelocity(m, rng, 0.5);
    const Eigen::VectorXd q1 = Plus(m, q, dq);
    EXPECT_NEAR(q1.segment<4>(3).norm(), 1.0, 1e-12);
    ForwardKinematics(m, d0, q);
    ForwardKinematics(m, d1, q1);
    const Eigen::Matrix3d expected =
        Eigen::AngleAxisd(dq.segment<3>(3).norm(), dq.segment<3>(3).normalized()).toRotationMatrix() *
        d0.base_rotation;
    EXPECT_LT((d1.base_rotation - expected).norm(), 1e-12);
  }
}

}  // namespace
}  // namespace alma::model::test
