// Whole-body controller on ALMA C (config/robot/alma_c.urdf): standing balances gravity and satisfies the
// priority-0 constraints (hierarchical and weighted), the arm force is tracked, bad input and failed solves
// give the damping command, and Update() does not allocate.
#include "alma/wbc/whole_body_controller.hpp"

#include "alma/model/algorithms.hpp"
#include "alma/testing/allocation_counter.hpp"
#include "ipopt_qp.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace alma::wbc {
namespace {

const model::Model& AlmaC() {
  static const model::Model m = model::Model::FromUrdfFile(std::string(ALMA_SOURCE_DIR) + "/config/robot/alma_c.urdf");
  return m;
}

// Bent legs, arm folded, base raised so that the lowest foot touches z = 0.
Eigen::VectorXd StandingQ(const model::Model& m) {
  Eigen::VectorXd q = m.Neutral();
  const auto set = [&](const char* name, double value) { q(7 + m.JointIndex(name)) = value; };
  set("LF_HFE", 0.6), set("LF_KFE", -1.2), set("RF_HFE", 0.6), set("RF_KFE", -1.2);
  set("LH_HFE", -0.6), set("LH_KFE", 1.2), set("RH_HFE", -0.6), set("RH_KFE", 1.2);
  set("ARM_SH_FLE", 0.5), set("ARM_EL_FLE", -1.0);
  model::Data<double> d(m);
  model::ForwardKinematics(m, d, q);
  double zmin = 1e9;
  for (const char* foot : {"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"}) {
    zmin = std::min(zmin, d.frame_position[m.FrameIndex(foot)].z());
  }
  q(2) -= zmin;
  return q;
}

WbcReference StandingReference(const WholeBodyController& wbc, const Eigen::VectorXd& q) {
  const model::Model& m = AlmaC();
  WbcReference r = wbc.MakeReference();
  r.base_position = q.head<3>();
  r.base_orientation = Eigen::Quaterniond(q(6), q(3), q(4), q(5));
  r.q_j = q.tail(m.nj());
  for (int c = 0; c < wbc.num_contacts(); ++c) {
    const bool foot = wbc.contact_frames()[c].find("_FOOT") != std::string::npos;
    r.contact_mode[c] = foot ? ContactMode::Stance : ContactMode::Free;
    if (foot) r.contact_force.col(c) = Eigen::Vector3d(0, 0, m.total_mass() * 9.81 / 4.0);
  }
  return r;
}

struct Residuals {
  double eom_full = 0, stance_acc = 0, torque_excess = 0, cone_excess = 0;
  Eigen::Vector3d force_sum = Eigen::Vector3d::Zero();
};

// Checks the solution against the full equations of motion with the returned torques (independent of the
// task assembly): M vdot + b = S' tau + sum J_c' f_c.
Residuals Check(const WholeBodyController& wbc, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                const WbcReference& r, const WbcCommand& cmd) {
  const model::Model& m = AlmaC();
  model::Data<double> d(m);
  model::Crba(m, d, q);
  model::NonlinearEffects(m, d, q, v);
  model::ForwardKinematics(m, d, q, v);
  const int nv = m.nv();
  const Eigen::VectorXd x = wbc.solution();
  Eigen::VectorXd lhs = d.M * x.head(nv) + d.nle;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(nv);
  rhs.tail(m.nj()) = cmd.tau_ff;
  Residuals out;
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, nv);
  const double mu = wbc.config().friction_coefficient;
  for (int c = 0; c < wbc.num_contacts(); ++c) {
    const int frame = m.FrameIndex(wbc.contact_frames()[c]);
    model::FrameJacobian(m, d, frame, J);
    const Eigen::Vector3d f = x.segment<3>(nv + 3 * c);
    rhs += J.topRows(3).transpose() * f;
    if (r.contact_mode[c] == ContactMode::Stance) {
      const Eigen::Vector3d acc =
          J.topRows(3) * x.head(nv) + model::FrameClassicalAccelerationBias(m, d, frame).head<3>();
      out.stance_acc = std::max(out.stance_acc, acc.norm());
      out.cone_excess = std::max({out.cone_excess, std::abs(f.x()) - mu * f.z(), std::abs(f.y()) - mu * f.z(),
                                  -f.z()});
    } else if (r.contact_mode[c] == ContactMode::Free) {
      out.cone_excess = std::max(out.cone_excess, f.norm());  // free contacts carry no force
    }
    out.force_sum += f;
  }
  out.eom_full = (lhs - rhs).lpNorm<Eigen::Infinity>();
  const Eigen::VectorXd limit = m.effort_limit();
  for (int j = 0; j < m.nj(); ++j) out.torque_excess = std::max(out.torque_excess, std::abs(cmd.tau_ff(j)) - limit(j));
  return out;
}

class WbcStanding : public ::testing::TestWithParam<HqpMode> {};

TEST_P(WbcStanding, BalancesGravityAndSatisfiesPriorityZero) {
  const model::Model& m = AlmaC();
  WbcConfig config;
  config.mode = GetParam();
  WholeBodyController wbc(m, config);
  EXPECT_EQ(wbc.num_contacts(), 6);
  EXPECT_EQ(wbc.num_variables(), 42);  // 24 accelerations + 6 contacts x 3
  const Eigen::VectorXd q = StandingQ(m);
  const Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  const WbcReference r = StandingReference(wbc, q);
  WbcCommand cmd = wbc.MakeCommand();
  ASSERT_EQ(wbc.Update(q, v, r, cmd), WbcStatus::Ok) << ToString(wbc.hqp().result().status);
  const Residuals res = Check(wbc, q, v, r, cmd);
  const double mg = m.total_mass() * 9.81;
  // Priority 0 holds in both modes.
  EXPECT_LE(res.eom_full, 1e-6 * mg);
  EXPECT_LE(res.stance_acc, 1e-6);
  EXPECT_LE(res.torque_excess, 1e-6);
  EXPECT_LE(res.cone_excess, 1e-5);  // N, with forces of about 140 N
  if (GetParam() == HqpMode::Hierarchical) {
    // Strict priorities: the robot stays at rest (priority 1), so the feet carry exactly m g.
    EXPECT_NEAR(res.force_sum.z(), mg, 1e-6 * mg);
    EXPECT_NEAR(res.force_sum.x(), 0.0, 1e-6 * mg);
    EXPECT_NEAR(res.force_sum.y(), 0.0, 1e-6 * mg);
    EXPECT_LE(wbc.solution().head(m.nv()).lpNorm<Eigen::Infinity>(), 1e-5);
  } else {
    // Weighted: the equal-split force reference trades off against the motion tasks (small accelerations).
    EXPECT_NEAR(res.force_sum.z(), mg, 0.01 * mg);
    EXPECT_LE(wbc.solution().head(6).lpNorm<Eigen::Infinity>(), 0.1);
  }
  // Joint command: planned joints, gains from the config.
  EXPECT_TRUE(cmd.q_des.isApprox(r.q_j));
  EXPECT_EQ(cmd.kd(0), 2.0);
}

INSTANTIATE_TEST_SUITE_P(Modes, WbcStanding, ::testing::Values(HqpMode::Hierarchical, HqpMode::Weighted));

TEST(Wbc, LeastSquaresAndEliminatedPriorityZeroAgree) {
  const model::Model& m = AlmaC();
  WbcConfig hard_cfg, soft_cfg;
  soft_cfg.hard_priority0_equalities = false;
  WholeBodyController hard(m, hard_cfg), soft(m, soft_cfg);
  const Eigen::VectorXd q = StandingQ(m);
  Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  v(6) = 0.3;
  WbcReference r = StandingReference(hard, q);
  r.base_linear_acceleration = Eigen::Vector3d(0.2, -0.1, 0.3);
  r.contact_mode[1] = ContactMode::Free;  // RF swing
  r.contact_position.col(1) = Eigen::Vector3d(0.4, -0.2, 0.1);
  WbcCommand a = hard.MakeCommand(), b = soft.MakeCommand();
  ASSERT_EQ(hard.Update(q, v, r, a), WbcStatus::Ok);
  ASSERT_EQ(soft.Update(q, v, r, b), WbcStatus::Ok);
  EXPECT_LE((a.tau_ff - b.tau_ff).lpNorm<Eigen::Infinity>(), 1e-3);  // N m
  EXPECT_LE((hard.solution().head(m.nv()) - soft.solution().head(m.nv())).lpNorm<Eigen::Infinity>(), 1e-3);
}

TEST(Wbc, TracksPlannedManipulationForceAndBaseAcceleration) {
  const model::Model& m = AlmaC();
  WholeBodyController wbc(m, WbcConfig{});
  const Eigen::VectorXd q = StandingQ(m);
  Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  v(0) = 0.1;  // moving base
  WbcReference r = StandingReference(wbc, q);
  r.base_linear_velocity.x() = 0.1;
  r.base_linear_acceleration = Eigen::Vector3d(0.3, 0.0, 0.0);
  int ee = -1;
  for (int c = 0; c < wbc.num_contacts(); ++c) {
    if (wbc.contact_frames()[c] == "ARM_EE") ee = c;
  }
  ASSERT_GE(ee, 0);
  r.contact_mode[ee] = ContactMode::Manipulation;
  r.contact_force.col(ee) = Eigen::Vector3d(-20.0, 5.0, 0.0);  // the door pushes back on the EE
  WbcCommand cmd = wbc.MakeCommand();
  ASSERT_EQ(wbc.Update(q, v, r, cmd), WbcStatus::Ok);
  EXPECT_LE((wbc.solution().segment<3>(m.nv() + 3 * ee) - r.contact_force.col(ee)).norm(), 0.05);
  const Residuals res = Check(wbc, q, v, r, cmd);
  EXPECT_LE(res.eom_full, 1e-6 * m.total_mass() * 9.81);
  EXPECT_LE(res.stance_acc, 1e-6);
  EXPECT_LE(res.cone_excess, 1e-5);  // N, with forces of about 140 N
  // Horizontal force balance: sum f_x = m a_com,x; the base accelerates forward.
  EXPECT_GT(res.force_sum.x(), 0.0);
}

// The real WBC problem (ALMA C, door-push-like: EE pushing, one foot in swing, moving base) against a sequence of
// Ipopt problems built from the same task data (independent solver, explicit priority constraints).
TEST(Wbc, HierarchyAgreesWithIpoptOnTheRealProblem) {
  const model::Model& m = AlmaC();
  for (const bool hard : {true, false}) {
    WbcConfig config;
    config.hard_priority0_equalities = hard;
    WholeBodyController wbc(m, config);
    const Eigen::VectorXd q = StandingQ(m);
    Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
    v(0) = 0.05, v(7) = 0.2, v(20) = -0.3;
    WbcReference r = StandingReference(wbc, q);
    r.base_linear_acceleration = Eigen::Vector3d(0.4, 0.1, -0.2);
    r.base_position.x() += 0.01;
    r.contact_mode[3] = ContactMode::Free;  // RH swing
    r.contact_position.col(3) = Eigen::Vector3d(-0.3, -0.2, 0.08);
    for (int c = 0; c < wbc.num_contacts(); ++c) {
      if (wbc.contact_frames()[c] == "ARM_EE") {
        r.contact_mode[c] = ContactMode::Manipulation;
        r.contact_force.col(c) = Eigen::Vector3d(-25.0, 4.0, 2.0);
      }
    }
    r.q_j(m.JointIndex("ARM_SH_FLE")) += 0.1;
    WbcCommand cmd = wbc.MakeCommand();
    ASSERT_EQ(wbc.Update(q, v, r, cmd), WbcStatus::Ok);
    bool ok = false;
    const Eigen::VectorXd ref = test::SolveHierarchyWithIpopt(wbc.hqp(), &ok);
    ASSERT_TRUE(ok);
    const Eigen::VectorXd x = wbc.hqp().result().x;  // scaled variables (forces / f_s)
    EXPECT_LE((x - ref).lpNorm<Eigen::Infinity>(), 1e-5 * (1.0 + ref.lpNorm<Eigen::Infinity>()))
        << "hard " << hard << "\nhqp   " << x.transpose() << "\nipopt " << ref.transpose();
  }
}

TEST(Wbc, RejectsNonFiniteAndOutOfRangeInputWithDamping) {
  const model::Model& m = AlmaC();
  WbcConfig config;
  config.damping_kd = 7.0;
  WholeBodyController wbc(m, config);
  const Eigen::VectorXd q = StandingQ(m);
  const Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  const WbcReference good = StandingReference(wbc, q);
  WbcCommand cmd = wbc.MakeCommand();
  ASSERT_EQ(wbc.Update(q, v, good, cmd), WbcStatus::Ok);
  const auto expect_damping = [&](const WbcCommand& c) {
    EXPECT_TRUE(c.tau_ff.isZero());
    EXPECT_TRUE(c.kp.isZero());
    EXPECT_TRUE((c.kd.array() == 7.0).all());
    EXPECT_TRUE(c.qd_des.isZero());
    EXPECT_TRUE(c.tau_ff.allFinite() && c.q_des.allFinite());
  };
  {
    WbcReference r = good;
    r.q_j(3) = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(wbc.Update(q, v, r, cmd), WbcStatus::RejectedInput);
    EXPECT_STREQ(wbc.rejection_reason(), "reference: non-finite joint value");
    expect_damping(cmd);
  }
  {
    WbcReference r = good;
    r.contact_force(2, 0) = 1e7;
    EXPECT_EQ(wbc.Update(q, v, r, cmd), WbcStatus::RejectedInput);
    expect_damping(cmd);
  }
  {
    WbcReference r = good;
    r.q_j(0) = 10.0;  // far outside LF_HAA's limits
    EXPECT_EQ(wbc.Update(q, v, r, cmd), WbcStatus::RejectedInput);
    expect_damping(cmd);
  }
  {
    Eigen::VectorXd bad_v = v;
    bad_v(10) = std::numeric_limits<double>::infinity();
    EXPECT_EQ(wbc.Update(q, bad_v, good, cmd), WbcStatus::RejectedInput);
    expect_damping(cmd);
  }
  {
    Eigen::VectorXd bad_q = q;
    bad_q(1) = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(wbc.Update(bad_q, v, good, cmd), WbcStatus::RejectedInput);
    expect_damping(cmd);
  }
  // Good input again: back to normal operation.
  EXPECT_EQ(wbc.Update(q, v, good, cmd), WbcStatus::Ok);
  EXPECT_FALSE(cmd.tau_ff.isZero());
}

TEST(Wbc, RepeatedSolveFailuresHoldLastThenLatchTheDampingFault) {
  const model::Model& m = AlmaC();
  // Actuators of 0.01 % of the URDF effort and an almost friction-less ground: in flight (no contact) the
  // priority-0 physics is feasible (free fall), but standing with f_z >= 0, |f_t| <= mu f_z and no joint torque
  // cannot keep the feet still while the legs collapse.
  WbcConfig config;
  config.max_consecutive_failures = 3;
  config.torque_limit_scale = 1e-4;
  config.friction_coefficient = 1e-3;
  WholeBodyController wbc(m, config);
  const Eigen::VectorXd q = StandingQ(m);
  const Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  const WbcReference standing = StandingReference(wbc, q);
  WbcReference flight = standing;
  for (auto& mode : flight.contact_mode) mode = ContactMode::Free;
  flight.contact_force.setZero();
  WbcCommand cmd = wbc.MakeCommand();
  ASSERT_EQ(wbc.Update(q, v, flight, cmd), WbcStatus::Ok);
  const Eigen::VectorXd good_tau = cmd.tau_ff;
  EXPECT_EQ(wbc.Update(q, v, standing, cmd), WbcStatus::HoldingLast) << ToString(wbc.hqp().result().status);
  EXPECT_TRUE(cmd.tau_ff.isApprox(good_tau));
  EXPECT_EQ(wbc.consecutive_failures(), 1);
  EXPECT_EQ(wbc.Update(q, v, standing, cmd), WbcStatus::HoldingLast);
  EXPECT_TRUE(cmd.tau_ff.isApprox(good_tau));
  EXPECT_EQ(wbc.Update(q, v, standing, cmd), WbcStatus::Fault);
  const auto expect_damping = [&] {
    EXPECT_TRUE(cmd.tau_ff.isZero());
    EXPECT_TRUE(cmd.kp.isZero());
    EXPECT_TRUE((cmd.kd.array() == config.damping_kd).all());
  };
  expect_damping();
  EXPECT_EQ(wbc.Update(q, v, flight, cmd), WbcStatus::Fault);  // latched even with a feasible reference
  expect_damping();
  wbc.Reset();
  EXPECT_EQ(wbc.Update(q, v, flight, cmd), WbcStatus::Ok);
  EXPECT_TRUE(cmd.tau_ff.isApprox(good_tau, 1e-9));
}

TEST(Wbc, UpdateDoesNotAllocate) {
  const model::Model& m = AlmaC();
  WholeBodyController wbc(m, WbcConfig{});
  const Eigen::VectorXd q = StandingQ(m);
  const Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv());
  WbcReference r = StandingReference(wbc, q);
  WbcCommand cmd = wbc.MakeCommand();
  ASSERT_EQ(wbc.Update(q, v, r, cmd), WbcStatus::Ok);
  r.base_linear_acceleration.x() = 0.2;
  alma::testing::StartCountingAllocations();
  const WbcStatus a = wbc.Update(q, v, r, cmd);
  const WbcStatus b = wbc.Update(q, v, r, cmd);
  const std::size_t count = alma::testing::StopCountingAllocations();
  EXPECT_EQ(a, WbcStatus::Ok);
  EXPECT_EQ(b, WbcStatus::Ok);
  EXPECT_EQ(count, 0u);
}

TEST(Wbc, RejectsBadConfig) {
  const model::Model& m = AlmaC();
  WbcConfig c;
  c.contact_frames = {"LF_FOOT", "NO_SUCH_FRAME"};
  EXPECT_THROW(WholeBodyController(m, c), std::invalid_argument);
  WbcConfig g;
  g.joint_kp = Eigen::VectorXd::Ones(3);
  EXPECT_THROW(WholeBodyController(m, g), std::invalid_argument);
}

}  // namespace
}  // namespace alma::wbc
