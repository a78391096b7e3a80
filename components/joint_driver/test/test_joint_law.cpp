// Joint law (2.19), limits and modes.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <random>

#include "alma/joint_driver/joint_law.hpp"
#include "alma/joint_driver/limits.hpp"

namespace alma::joint_driver {
namespace {

JointLawConfig Config(int n) {
  JointLawConfig c;
  c.tau_max = Eigen::VectorXd::Constant(n, 80.0);
  c.qd_max = Eigen::VectorXd::Constant(n, 7.5);
  c.kd_damping = Eigen::VectorXd::Constant(n, 3.0);
  c.velocity_limit_gain = 10.0;
  return c;
}

TEST(JointLaw, ActiveIsEquation219) {
  const int n = 18;
  JointLaw law(Config(n));
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  JointTarget t(n);
  t.SetMode(JointMode::kActive);
  Eigen::VectorXd q(n), qd(n), tau(n);
  std::uint16_t faults[18];
  for (int k = 0; k < 100; ++k) {
    for (int j = 0; j < n; ++j) {
      t.q_des[j] = u(rng), t.qd_des[j] = u(rng), t.tau_ff[j] = 10 * u(rng);
      t.kp[j] = 10 * (u(rng) + 1), t.kd[j] = u(rng) + 1;  // |tau| < 10 + 40 + 8 < 80: no limit
      q[j] = u(rng), qd[j] = 3 * u(rng);
    }
    law.Compute(t, q, qd, tau, faults);
    for (int j = 0; j < n; ++j) {
      const double ref = t.tau_ff[j] + t.kp[j] * (t.q_des[j] - q[j]) + t.kd[j] * (t.qd_des[j] - qd[j]);
      EXPECT_DOUBLE_EQ(tau[j], ref);
      EXPECT_EQ(faults[j], 0);
    }
  }
}

TEST(JointLaw, TorqueLimit) {
  JointLaw law(Config(2));
  JointTarget t(2);
  t.SetMode(JointMode::kActive);
  t.tau_ff << 200.0, -150.0;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(2), qd = Eigen::VectorXd::Zero(2), tau(2);
  std::uint16_t f[2];
  law.Compute(t, q, qd, tau, f);
  EXPECT_DOUBLE_EQ(tau[0], 80.0);
  EXPECT_DOUBLE_EQ(tau[1], -80.0);
  EXPECT_TRUE(f[0] & kFaultTorqueLimited);
  EXPECT_TRUE(f[1] & kFaultTorqueLimited);
}

TEST(JointLaw, VelocityLimitOnlyBrakes) {
  JointLaw law(Config(3));
  JointTarget t(3);
  t.SetMode(JointMode::kActive);
  t.tau_ff << 30.0, -30.0, -30.0;  // joint 0 pushes further beyond +qd_max; 1 and 2 brake / push
  Eigen::VectorXd q = Eigen::VectorXd::Zero(3), qd(3), tau(3);
  qd << 8.0, 8.0, -9.0;
  std::uint16_t f[3];
  law.Compute(t, q, qd, tau, f);
  EXPECT_DOUBLE_EQ(tau[0], -10.0 * (8.0 - 7.5));  // accelerating torque replaced by the limiter's brake
  EXPECT_DOUBLE_EQ(tau[1], -30.0);                 // braking torque passes
  EXPECT_DOUBLE_EQ(tau[2], 10.0 * 1.5);            // below -qd_max: pushing further is cut, brake applies
  for (int j = 0; j < 3; ++j) EXPECT_TRUE(f[j] & kFaultVelocityLimited);
  qd << 7.0, -7.0, 0.0;  // within the limit: untouched
  law.Compute(t, q, qd, tau, f);
  EXPECT_DOUBLE_EQ(tau[0], 30.0);
  EXPECT_EQ(f[0], 0);
}

TEST(JointLaw, Modes) {
  JointLaw law(Config(3));
  JointTarget t(3);
  t.mode = {JointMode::kDisabled, JointMode::kDamping, JointMode::kActive};
  t.tau_ff << 5.0, 5.0, 5.0;
  t.kp << 10.0, 10.0, 10.0;
  Eigen::VectorXd q = Eigen::VectorXd::Constant(3, 0.1), qd = Eigen::VectorXd::Constant(3, 2.0), tau(3);
  std::uint16_t f[3];
  law.Compute(t, q, qd, tau, f);
  EXPECT_EQ(tau[0], 0.0);
  EXPECT_DOUBLE_EQ(tau[1], -3.0 * 2.0);
  EXPECT_DOUBLE_EQ(tau[2], 5.0 + 10.0 * (0.0 - 0.1));
  // Invalid commands (NaN, negative gain, unknown mode) fall back to damping and are flagged.
  t.mode = {JointMode::kActive, JointMode::kActive, static_cast<JointMode>(7)};
  t.q_des[0] = std::numeric_limits<double>::quiet_NaN();
  t.kp[1] = -1.0;
  law.Compute(t, q, qd, tau, f);
  for (int j = 0; j < 3; ++j) {
    EXPECT_DOUBLE_EQ(tau[j], -6.0);
    EXPECT_TRUE(f[j] & kFaultBadCommand);
  }
}

TEST(JointLaw, ConfigValidation) {
  JointLawConfig c = Config(2);
  c.tau_max[1] = 0.0;
  EXPECT_THROW(JointLaw{c}, std::invalid_argument);
  c = Config(2);
  c.qd_max.resize(1);
  EXPECT_THROW(JointLaw{c}, std::invalid_argument);
  c = Config(2);
  c.kd_damping[0] = -1.0;
  EXPECT_THROW(JointLaw{c}, std::invalid_argument);
}

/// One joint of inertia I under the law, held over h per step (what the simulator does with the driver's torque):
/// the largest |qd| over the last of `steps` steps from qd0.
double HeldLawResponse(const JointLaw& law, double I, double h, double kp, double kd, double qd0, int steps) {
  JointTarget t(1);
  t.SetMode(JointMode::kActive);
  t.kp[0] = kp;
  t.kd[0] = kd;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(1), qd = Eigen::VectorXd::Constant(1, qd0), tau(1);
  std::uint16_t f[1];
  double last = 0.0;
  for (int k = 0; k < steps; ++k) {
    law.Compute(t, q, qd, tau, f);
    qd[0] += h * tau[0] / I;  // semi-implicit Euler of I qdd = tau
    q[0] += h * qd[0];
    last = std::abs(qd[0]);
  }
  return last;
}

TEST(JointLaw, StablePdDampsASmallInertiaAtTheStepRate) {
  // ALMA C's wrist roll: I = 0.75e-3 kg m^2, the WBC's kd = 2 N m s/rad, a 1 kHz law: kd h / I = 2.7 > 2.
  const double I = 0.75e-3, h = 1e-3;
  JointLawConfig explicit_config = Config(1);
  explicit_config.tau_max[0] = 1e6;  // no saturation: the instability itself
  const JointLaw explicit_law(explicit_config);
  EXPECT_GT(HeldLawResponse(explicit_law, I, h, 0.0, 2.0, 1.0, 200), 10.0) << "the explicit damper should diverge";
  JointLawConfig stable = explicit_config;
  stable.period_s = h;
  stable.inertia = Eigen::VectorXd::Constant(1, I);
  const JointLaw stable_law(stable);
  EXPECT_LT(HeldLawResponse(stable_law, I, h, 0.0, 2.0, 1.0, 200), 1e-6);
  EXPECT_LT(HeldLawResponse(stable_law, I, h, 400.0, 40.0, 1.0, 200), 1e-3);  // stiff gains too
  // A large inertia sees the plain law (2.19) within a per mille.
  JointLawConfig heavy = Config(1);
  heavy.period_s = h;
  heavy.inertia = Eigen::VectorXd::Constant(1, 50.0);
  const JointLaw heavy_law(heavy), plain_law(Config(1));
  JointTarget t(1);
  t.SetMode(JointMode::kActive);
  t.q_des[0] = 0.3, t.qd_des[0] = 0.1, t.kp[0] = 20.0, t.kd[0] = 2.0, t.tau_ff[0] = 1.0;
  Eigen::VectorXd q = Eigen::VectorXd::Constant(1, 0.1), qd = Eigen::VectorXd::Constant(1, -0.2), a(1), b(1);
  std::uint16_t f[1];
  heavy_law.Compute(t, q, qd, a, f);
  plain_law.Compute(t, q, qd, b, f);
  EXPECT_NEAR(a[0], b[0], 1e-3 * std::abs(b[0]));
  // The damping mode is damped the same way.
  JointTarget d(1);
  d.SetMode(JointMode::kDamping);
  stable_law.Compute(d, q, Eigen::VectorXd::Constant(1, 1.0), a, f);
  EXPECT_LT(std::abs(a[0]), stable.kd_damping[0]);
  EXPECT_LT(h * std::abs(a[0]) / I, 1.0) << "one step must not reverse the joint";
}

TEST(JointLaw, StablePdConfigValidation) {
  JointLawConfig c = Config(2);
  c.period_s = 1e-3;
  EXPECT_THROW(JointLaw{c}, std::invalid_argument);  // no inertias
  c.inertia = Eigen::VectorXd::Constant(2, 1e-3);
  c.inertia[1] = 0.0;
  EXPECT_THROW(JointLaw{c}, std::invalid_argument);
  c.inertia[1] = 1e-3;
  EXPECT_NO_THROW(JointLaw{c});
  c.period_s = -1.0;
  EXPECT_THROW(JointLaw{c}, std::invalid_argument);
}

TEST(JointLaw, LimitsFromAlmaUrdf) {
  const std::string urdf = std::string(ALMA_SOURCE_DIR) + "/config/robot/alma_c.urdf";
  if (!std::filesystem::exists(urdf)) GTEST_SKIP() << urdf << " missing";
  const JointLawConfig c = LimitsFromUrdf(urdf, AlmaJointNames(), 2.0);
  ASSERT_EQ(c.tau_max.size(), 18);
  EXPECT_DOUBLE_EQ(c.tau_max[0], 80.0);   // LF_HAA
  EXPECT_DOUBLE_EQ(c.qd_max[0], 7.5);
  EXPECT_THROW(LimitsFromUrdf(urdf, {"NO_SUCH_JOINT"}, 1.0), std::runtime_error);
  EXPECT_THROW(LimitsFromUrdf("/nonexistent.urdf", AlmaJointNames(), 1.0), std::runtime_error);
}

}  // namespace
}  // namespace alma::joint_driver
