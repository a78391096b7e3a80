// PlanAdapter on hand-built MpcPlan messages (the planner's layout for ALMA C with one ARM_EE contact point and a
// 1-DoF door: nx 32, nu 35): interpolation, zero-order hold, feedback gains, base pose/twist, contact schedule and
// forces, swing-foot kinematics, and validation (dimensions, non-finite values, stale/future plans).
#include "alma/model/algorithms.hpp"
#include "alma/planner/euler.hpp"
#include "alma/planner/layout.hpp"
#include "alma/wbc/plan_adapter.hpp"
#include "alma/wbc/wbc_component.hpp"
#include "alma/testing/allocation_counter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace alma::wbc {
namespace {

using planner::Layout;

const model::Model& AlmaC() {
  static const model::Model m =
      model::Model::FromUrdfFile(std::string(ALMA_SOURCE_DIR) + "/config/robot/alma_c.urdf", model::ModelOptions::AlmaC());
  return m;
}

const std::vector<std::string> kContacts{"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT", "ARM_EE", "ARM_ELBOW"};

PlanAdapterConfig DoorConfig() {
  PlanAdapterConfig c;
  c.manipulation_frames = {"ARM_EE"};
  c.object_dofs = {1};
  c.max_age_s = 10.0;
  return c;
}

constexpr uint64_t kT0 = 5'000'000'000ull;
constexpr double kDt = 0.1;

// Three nodes; base moves +0.1 m in x and +0.02 rad in yaw per node; joint 0 moves +0.05 rad per node; node 1
// has LF in swing and the EE pair active. Inputs differ per node so that the hold is visible.
msg::MpcPlan MakePlan(const Layout& l, std::mt19937& rng) {
  std::uniform_real_distribution<double> uni(-0.3, 0.3);
  const int nodes = 3, nx = l.nx(), nu = l.nu();
  msg::MpcPlan p{};
  p.t0_ns(kT0);
  p.dt(kDt);
  p.nodes(nodes);
  p.nx(nx);
  p.nu(nu);
  p.x().assign(static_cast<size_t>(nodes) * nx, 0.0);
  p.u().assign(static_cast<size_t>(nodes) * nu, 0.0);
  p.foot_contact().assign(nodes, 0x0f);
  p.manip_contact().assign(nodes, 0);
  const double base_q[18] = {0, 0.6, -1.2, 0, 0.6, -1.2, 0, -0.6, 1.2, 0, -0.6, 1.2, 0, 0.5, -1.0, 0, 0, 0};
  for (int k = 0; k < nodes; ++k) {
    double* x = p.x().data() + k * nx;
    double* u = p.u().data() + k * nu;
    x[Layout::kMomentum + 0] = 3.0;  // some linear momentum
    x[Layout::kBasePosition + 0] = 0.1 * k;
    x[Layout::kBasePosition + 2] = 0.5;
    x[Layout::kBaseEuler + 0] = 0.2 + 0.02 * k;  // yaw
    x[Layout::kBaseEuler + 1] = 0.05;           // pitch
    x[Layout::kBaseEuler + 2] = -0.03;          // roll
    for (int j = 0; j < 18; ++j) x[Layout::kJoints + j] = base_q[j];
    x[Layout::kJoints + 0] += 0.05 * k;
    x[l.ObjectPosition(0)] = 0.1 * k;
    for (int f = 0; f < 4; ++f) {
      u[l.GaitForce(f) + 0] = uni(rng) * 10;
      u[l.GaitForce(f) + 1] = uni(rng) * 10;
      u[l.GaitForce(f) + 2] = 100.0 + 10 * k + f;
    }
    u[l.ManipulationForce(0) + 0] = 20.0 + k;
    u[l.ManipulationForce(0) + 2] = -5.0;
    for (int j = 0; j < 18; ++j) u[l.JointVelocity() + j] = 0.01 * (j + 1) * (k + 1);
  }
  p.foot_contact()[1] = 0x0e;  // LF (bit 0) in swing
  p.manip_contact()[1] = 0x01;
  p.has_gains(false);
  p.gain_nodes(0);
  p.solver_status(0);
  return p;
}

Layout DoorLayout() { return Layout(18, 4, 1, {1}); }

TEST(PlanAdapter, DimensionsFollowThePlannerLayout) {
  PlanAdapter a(AlmaC(), DoorConfig(), kContacts);
  EXPECT_EQ(a.expected_nx(), 32);  // the door_push_arm planner publishes nx 32, nu 35
  EXPECT_EQ(a.expected_nu(), 35);
  EXPECT_EQ(a.num_pairs(), 1);
  EXPECT_EQ(a.PairContact(0), 4);  // ARM_EE
  // A planner that prices arm joint accelerations carries the 6 arm velocities of the previous node.
  PlanAdapterConfig c = DoorConfig();
  c.previous_arm_velocities = 6;
  PlanAdapter b(AlmaC(), c, kContacts);
  EXPECT_EQ(b.expected_nx(), 38);
  EXPECT_EQ(b.expected_nu(), 35);
  std::mt19937 rng(3);
  EXPECT_EQ(b.Validate(ViewOf(MakePlan(DoorLayout(), rng))), PlanStatus::BadDimensions);  // nx 32
}

TEST(PlanAdapter, InterpolatesStateHoldsInputAndMapsContacts) {
  std::mt19937 rng(7);
  const Layout l = DoorLayout();
  const msg::MpcPlan plan = MakePlan(l, rng);
  PlanAdapter a(AlmaC(), DoorConfig(), kContacts);
  WholeBodyController wbc(AlmaC(), WbcConfig{});
  WbcReference ref = wbc.MakeReference();
  ASSERT_EQ(a.Validate(ViewOf(plan)), PlanStatus::Ok) << a.reason();

  // t = t0 + 0.125 s: node 1, fraction 0.25.
  const uint64_t t = kT0 + 125'000'000ull;
  ASSERT_EQ(a.Evaluate(ViewOf(plan), t, nullptr, nullptr, ref), PlanStatus::Ok) << a.reason();
  EXPECT_EQ(a.node(), 1);
  EXPECT_NEAR(a.fraction(), 0.25, 1e-9);
  EXPECT_NEAR(ref.base_position.x(), 0.125, 1e-12);
  EXPECT_NEAR(ref.base_position.z(), 0.5, 1e-12);
  const Eigen::Vector3d e(0.2 + 0.025, 0.05, -0.03);
  const Eigen::Quaterniond expected(Eigen::AngleAxisd(e[0], Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(e[1], Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(e[2], Eigen::Vector3d::UnitX()));
  EXPECT_NEAR(std::abs(ref.base_orientation.dot(expected)), 1.0, 1e-12);
  // Twist from the difference of nodes 1 and 2: 1 m/s in x; omega = T(e) (0.2 rad/s yaw rate) = 0.2 about z.
  EXPECT_NEAR(ref.base_linear_velocity.x(), 1.0, 1e-9);
  EXPECT_NEAR(ref.base_linear_velocity.y(), 0.0, 1e-12);
  EXPECT_NEAR((ref.base_angular_velocity - Eigen::Vector3d(0, 0, 0.2)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(ref.q_j(0), 0.05 * 1.25, 1e-12);
  EXPECT_NEAR(ref.q_j(1), 0.6, 1e-12);
  // Zero-order hold: v_j of node 1.
  for (int j = 0; j < 18; ++j) EXPECT_NEAR(ref.qd_j(j), 0.01 * (j + 1) * 2, 1e-12);
  // Contacts of node 1: LF free, others stance with f_g, EE manipulating with f_m, elbow free.
  const double* u1 = plan.u().data() + l.nu();
  EXPECT_EQ(ref.contact_mode[0], ContactMode::Free);
  EXPECT_NEAR(ref.contact_force.col(0).norm(), 0.0, 1e-12);
  for (int f = 1; f < 4; ++f) {
    EXPECT_EQ(ref.contact_mode[f], ContactMode::Stance);
    for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(ref.contact_force(i, f), u1[l.GaitForce(f) + i]);
  }
  EXPECT_EQ(ref.contact_mode[4], ContactMode::Manipulation);
  EXPECT_DOUBLE_EQ(ref.contact_force(0, 4), 21.0);
  EXPECT_DOUBLE_EQ(ref.contact_force(2, 4), -5.0);
  EXPECT_EQ(ref.contact_mode[5], ContactMode::Free);
  // Swing foot: position of the planned configuration (independent forward kinematics here).
  const model::Model& m = AlmaC();
  Eigen::VectorXd q = m.Neutral();
  q.head<3>() = ref.base_position;
  q.segment<4>(3) = expected.coeffs();
  q.tail(18) = ref.q_j;
  model::Data<double> d(m);
  model::ForwardKinematics(m, d, q);
  EXPECT_NEAR((ref.contact_position.col(0) - d.frame_position[m.FrameIndex("LF_FOOT")]).norm(), 0.0, 1e-9);
  // Velocity of the planned foot by finite differences of the planned configuration.
  Eigen::VectorXd vplan(m.nv());
  vplan << ref.base_linear_velocity, ref.base_angular_velocity, ref.qd_j;
  Eigen::VectorXd q2(m.nq());
  const double h = 1e-6;
  model::Integrate(m, q, Eigen::VectorXd(h * vplan), q2);
  model::Data<double> d2(m);
  model::ForwardKinematics(m, d2, q2);
  const Eigen::Vector3d fd =
      (d2.frame_position[m.FrameIndex("LF_FOOT")] - d.frame_position[m.FrameIndex("LF_FOOT")]) / h;
  EXPECT_NEAR((ref.contact_velocity.col(0) - fd).norm(), 0.0, 1e-4);

  // t = t0 + 0.03 s: node 0 (all in stance, no manipulation).
  ASSERT_EQ(a.Evaluate(ViewOf(plan), kT0 + 30'000'000ull, nullptr, nullptr, ref), PlanStatus::Ok);
  EXPECT_EQ(a.node(), 0);
  for (int f = 0; f < 4; ++f) EXPECT_EQ(ref.contact_mode[f], ContactMode::Stance);
  EXPECT_EQ(ref.contact_mode[4], ContactMode::Free);
  EXPECT_NEAR(ref.contact_force.col(4).norm(), 0.0, 1e-12);
  // The last node (t = t0 + 0.2 s exactly) is within the horizon: node 1 at fraction 1.
  ASSERT_EQ(a.Evaluate(ViewOf(plan), kT0 + 200'000'000ull, nullptr, nullptr, ref), PlanStatus::Ok);
  EXPECT_NEAR(ref.base_position.x(), 0.2, 1e-12);
}

// Joint acceleration feed-forward (option): a first-order hold of the planned joint velocities, qd_j*(t) from
// v_j,k-1 at t_k to v_j,k at t_k+1 (the velocity the plan predicts at the end of node k's step), and qdd_j* their
// rate; at node 0 the arm ramps from the plan's v_a,prev, the other joints hold v_j,0. The default stays the
// zero-order hold with zero acceleration.
TEST(PlanAdapter, JointAccelerationFeedForwardIsTheRateOfThePlannedJointVelocities) {
  std::mt19937 rng(7);
  const Layout l = DoorLayout();
  const msg::MpcPlan plan = MakePlan(l, rng);  // v_j,k = 0.01 (j + 1) (k + 1), dt = 0.1 s
  PlanAdapterConfig config = DoorConfig();
  config.joint_acceleration_feedforward = true;
  PlanAdapter a(AlmaC(), config, kContacts);
  WholeBodyController wbc(AlmaC(), WbcConfig{});
  WbcReference ref = wbc.MakeReference();
  ASSERT_EQ(a.Validate(ViewOf(plan)), PlanStatus::Ok) << a.reason();
  ASSERT_EQ(a.Evaluate(ViewOf(plan), kT0 + 125'000'000ull, nullptr, nullptr, ref), PlanStatus::Ok) << a.reason();
  for (int j = 0; j < 18; ++j) {
    EXPECT_NEAR(ref.qdd_j(j), 0.01 * (j + 1) / 0.1, 1e-9);                  // (v_1 - v_0) / dt
    EXPECT_NEAR(ref.qd_j(j), 0.01 * (j + 1) + 0.25 * 0.01 * (j + 1), 1e-9);  // a quarter of the way to v_1
  }
  {  // node 0 of a plan that carries v_a,prev (the arm joints are the last six, ARM_SH_ROT..ARM_WR_ROT)
    const Layout l6(18, 4, 1, {1}, 6);
    msg::MpcPlan with_prev = MakePlan(l6, rng);
    for (int s = 0; s < 6; ++s) with_prev.x()[l6.PreviousArmVelocity() + s] = -0.1 * (s + 1);
    PlanAdapterConfig c6 = config;
    c6.previous_arm_velocities = 6;
    PlanAdapter b(AlmaC(), c6, kContacts);
    ASSERT_EQ(b.Validate(ViewOf(with_prev)), PlanStatus::Ok) << b.reason();
    ASSERT_EQ(b.Evaluate(ViewOf(with_prev), kT0 + 50'000'000ull, nullptr, nullptr, ref), PlanStatus::Ok);
    for (int j = 0; j < 12; ++j) {  // legs: v_j,0 held
      EXPECT_NEAR(ref.qdd_j(j), 0.0, 1e-12);
      EXPECT_NEAR(ref.qd_j(j), 0.01 * (j + 1), 1e-12);
    }
    for (int s = 0; s < 6; ++s) {  // arm: half way from v_a,prev to v_a,0
      const double v0 = 0.01 * (12 + s + 1), prev = -0.1 * (s + 1);
      EXPECT_NEAR(ref.qdd_j(12 + s), (v0 - prev) / 0.1, 1e-9);
      EXPECT_NEAR(ref.qd_j(12 + s), 0.5 * (prev + v0), 1e-9);
    }
  }
  PlanAdapter zoh(AlmaC(), DoorConfig(), kContacts);
  ASSERT_EQ(zoh.Validate(ViewOf(plan)), PlanStatus::Ok);
  ASSERT_EQ(zoh.Evaluate(ViewOf(plan), kT0 + 125'000'000ull, nullptr, nullptr, ref), PlanStatus::Ok);
  EXPECT_NEAR(ref.qdd_j.norm(), 0.0, 1e-15);
  EXPECT_NEAR(ref.qd_j(0), 0.02, 1e-12);
}

// The base acceleration feed-forward realises the planned momentum rate (2.5): A_b(q*) vdot_b = m g + sum f and
// sum (r - r_G) x f, checked with an independent CMM and forward kinematics; without forces the base falls at g.
TEST(PlanAdapter, BaseAccelerationFeedForwardRealisesThePlannedMomentumRate) {
  std::mt19937 rng(11);
  const Layout l = DoorLayout();
  msg::MpcPlan plan = MakePlan(l, rng);
  PlanAdapter a(AlmaC(), DoorConfig(), kContacts);
  WholeBodyController wbc(AlmaC(), WbcConfig{});
  WbcReference ref = wbc.MakeReference();
  ASSERT_EQ(a.Validate(ViewOf(plan)), PlanStatus::Ok) << a.reason();
  const uint64_t t = kT0 + 125'000'000ull;  // node 1: LF in swing (its planned force still counts), EE pair active
  ASSERT_EQ(a.Evaluate(ViewOf(plan), t, nullptr, nullptr, ref), PlanStatus::Ok) << a.reason();

  const model::Model& m = AlmaC();
  Eigen::VectorXd q = m.Neutral();
  q.head<3>() = ref.base_position;
  q.segment<4>(3) = ref.base_orientation.coeffs();
  q.tail(18) = ref.q_j;
  model::Data<double> d(m);
  const Eigen::MatrixXd A = model::CentroidalMomentumMatrix(m, d, q);
  const double* u1 = plan.u().data() + l.nu();
  Eigen::Matrix<double, 6, 1> hdot;
  hdot << m.total_mass() * m.gravity(), Eigen::Vector3d::Zero();
  const char* feet[4] = {"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"};
  auto add = [&](const char* frame, const double* f3) {
    const Eigen::Vector3d f(f3[0], f3[1], f3[2]);
    hdot.head<3>() += f;
    hdot.tail<3>() += (d.frame_position[m.FrameIndex(frame)] - d.com).cross(f);
  };
  for (int f = 0; f < 4; ++f) add(feet[f], u1 + l.GaitForce(f));
  add("ARM_EE", u1 + l.ManipulationForce(0));
  Eigen::Matrix<double, 6, 1> vdot_b;
  vdot_b << ref.base_linear_acceleration, ref.base_angular_acceleration;
  EXPECT_LT((A.leftCols<6>() * vdot_b - hdot).norm(), 1e-9 * hdot.norm()) << vdot_b.transpose();
  EXPECT_GT(vdot_b.norm(), 0.1);  // the random plan's forces do not balance gravity

  // No planned force: free fall of the whole body (linear g, no rotation).
  for (int k = 0; k < static_cast<int>(plan.nodes()); ++k)
    for (int i = 0; i < 3 * 4 + 3; ++i) plan.u()[k * l.nu() + i] = 0.0;
  ASSERT_EQ(a.Validate(ViewOf(plan)), PlanStatus::Ok);
  ASSERT_EQ(a.Evaluate(ViewOf(plan), t, nullptr, nullptr, ref), PlanStatus::Ok);
  EXPECT_NEAR((ref.base_linear_acceleration - m.gravity()).norm(), 0.0, 1e-9);
  EXPECT_NEAR(ref.base_angular_acceleration.norm(), 0.0, 1e-9);

  // Switched off: no feed-forward.
  PlanAdapterConfig off = DoorConfig();
  off.acceleration_feedforward = false;
  PlanAdapter b(AlmaC(), off, kContacts);
  ASSERT_EQ(b.Validate(ViewOf(plan)), PlanStatus::Ok);
  ASSERT_EQ(b.Evaluate(ViewOf(plan), t, nullptr, nullptr, ref), PlanStatus::Ok);
  EXPECT_EQ(ref.base_linear_acceleration.norm(), 0.0);
  EXPECT_EQ(ref.base_angular_acceleration.norm(), 0.0);
}

TEST(PlanAdapter, YawInterpolatesAcrossTheWrap) {
  std::mt19937 rng(1);
  const Layout l = DoorLayout();
  msg::MpcPlan plan = MakePlan(l, rng);
  const double pi = 3.14159265358979323846;
  plan.x()[Layout::kBaseEuler] = pi - 0.05;
  plan.x()[l.nx() + Layout::kBaseEuler] = -pi + 0.05;
  PlanAdapter a(AlmaC(), DoorConfig(), kContacts);
  WbcReference ref = WholeBodyController(AlmaC(), WbcConfig{}).MakeReference();
  ASSERT_EQ(a.Validate(ViewOf(plan)), PlanStatus::Ok);
  ASSERT_EQ(a.Evaluate(ViewOf(plan), kT0 + 50'000'000ull, nullptr, nullptr, ref), PlanStatus::Ok);
  // Midway: yaw = pi (not 0), yaw rate +1 rad/s (not -62.8).
  const Eigen::Matrix3d R = ref.base_orientation.toRotationMatrix();
  EXPECT_NEAR(std::atan2(R(1, 0), R(0, 0)) * std::atan2(R(1, 0), R(0, 0)), pi * pi, 1e-6);
  EXPECT_NEAR(ref.base_angular_velocity.norm(), 1.0, 1e-6);
}

TEST(PlanAdapter, FeedbackGainsActOnTheMeasuredStateDeviation) {
  std::mt19937 rng(3);
  const Layout l = DoorLayout();
  msg::MpcPlan plan = MakePlan(l, rng);
  const int nx = l.nx(), nu = l.nu();
  plan.has_gains(true);
  plan.gain_nodes(1);  // only node 0 has gains
  plan.gains().assign(static_cast<size_t>(nu) * nx, 0.0);
  const int row = l.JointVelocity() + 0, col = Layout::kJoints + 0;  // v_j0 <- q_j0
  plan.gains()[static_cast<size_t>(row) * nx + col] = -2.0;
  const int row_f = l.GaitForce(1) + 2, col_z = Layout::kBasePosition + 2;  // f_RF,z <- base height
  plan.gains()[static_cast<size_t>(row_f) * nx + col_z] = -1000.0;

  PlanAdapter a(AlmaC(), DoorConfig(), kContacts);
  WbcReference ref = WholeBodyController(AlmaC(), WbcConfig{}).MakeReference();
  ASSERT_EQ(a.Validate(ViewOf(plan)), PlanStatus::Ok) << a.reason();
  // Evaluate at node 0, fraction 0 (x*(t) = x_0); the measured robot equals x_0 except q_j0 + 0.1, z - 0.01.
  ASSERT_EQ(a.Evaluate(ViewOf(plan), kT0, nullptr, nullptr, ref), PlanStatus::Ok);
  const model::Model& m = AlmaC();
  Eigen::VectorXd q(m.nq()), v = Eigen::VectorXd::Zero(m.nv());
  const Eigen::Vector3d e(plan.x()[Layout::kBaseEuler], plan.x()[Layout::kBaseEuler + 1],
                          plan.x()[Layout::kBaseEuler + 2]);
  q.head<3>() = Eigen::Vector3d(plan.x()[Layout::kBasePosition], plan.x()[Layout::kBasePosition + 1],
                                plan.x()[Layout::kBasePosition + 2] - 0.01);
  q.segment<4>(3) = Eigen::Quaterniond(planner::RotationZyx<double>(e)).coeffs();
  for (int j = 0; j < 18; ++j) q(7 + j) = plan.x()[Layout::kJoints + j];
  q(7) += 0.1;
  // Measured planner state: momentum A(q) v = 0 here, so the momentum gain columns must be zero for the test.
  const double qd0 = ref.qd_j(0), fz1 = ref.contact_force(2, 1);
  ASSERT_EQ(a.Evaluate(ViewOf(plan), kT0, &q, &v, ref), PlanStatus::Ok);
  EXPECT_NEAR(ref.qd_j(0), qd0 - 2.0 * 0.1, 1e-9);
  EXPECT_NEAR(ref.contact_force(2, 1), fz1 + 1000.0 * 0.01, 1e-6);
  for (int j = 1; j < 18; ++j) EXPECT_NEAR(ref.qd_j(j), plan.u()[l.JointVelocity() + j], 1e-12);
  // The measured state recovers the Euler angles and joints.
  Eigen::VectorXd xm(nx), xplan = Eigen::Map<const Eigen::VectorXd>(plan.x().data(), nx);
  a.MeasuredState(q, v, xplan, xm);
  EXPECT_NEAR((xm.segment<3>(Layout::kBaseEuler) - e).norm(), 0.0, 1e-12);
  EXPECT_NEAR(xm.segment<6>(Layout::kMomentum).norm(), 0.0, 1e-12);
  // Momentum of a moving robot: h = A(q) v, linear part = m * CoM velocity (base translation only).
  v.head<3>() = Eigen::Vector3d(0.5, 0, 0);
  a.MeasuredState(q, v, xplan, xm);
  EXPECT_NEAR(xm(Layout::kMomentum), m.total_mass() * 0.5, 1e-9);
  // Node 1 has no gains: no feedback there.
  v.setZero();
  ASSERT_EQ(a.Evaluate(ViewOf(plan), kT0 + 150'000'000ull, &q, &v, ref), PlanStatus::Ok);
  EXPECT_NEAR(ref.qd_j(0), plan.u()[nu + l.JointVelocity()], 1e-12);
  // Feedback switched off by configuration.
  PlanAdapterConfig off = DoorConfig();
  off.use_feedback = false;
  PlanAdapter b(AlmaC(), off, kContacts);
  ASSERT_EQ(b.Validate(ViewOf(plan)), PlanStatus::Ok);
  ASSERT_EQ(b.Evaluate(ViewOf(plan), kT0, &q, &v, ref), PlanStatus::Ok);
  EXPECT_NEAR(ref.qd_j(0), qd0, 1e-12);
}

TEST(PlanAdapter, RejectsInconsistentOrNonFinitePlans) {
  std::mt19937 rng(5);
  const Layout l = DoorLayout();
  const msg::MpcPlan good = MakePlan(l, rng);
  PlanAdapter a(AlmaC(), DoorConfig(), kContacts);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto check = [&](msg::MpcPlan p, PlanStatus expected, const char* what) {
    EXPECT_EQ(a.Validate(ViewOf(p)), expected) << what << ": " << a.reason();
    EXPECT_STRNE(a.reason(), "") << what;
  };
  EXPECT_EQ(a.Validate(ViewOf(good)), PlanStatus::Ok);
  {
    msg::MpcPlan p = good;
    p.nx(31);
    check(p, PlanStatus::BadDimensions, "nx");
  }
  {
    msg::MpcPlan p = good;
    p.nu(36);
    check(p, PlanStatus::BadDimensions, "nu");
  }
  {
    msg::MpcPlan p = good;
    p.x().resize(p.x().size() - 1);
    check(p, PlanStatus::BadDimensions, "short x");
  }
  {
    msg::MpcPlan p = good;
    p.u().resize(10);
    check(p, PlanStatus::BadDimensions, "short u");
  }
  {
    msg::MpcPlan p = good;
    p.foot_contact().resize(2);
    check(p, PlanStatus::BadDimensions, "short foot_contact");
  }
  {
    msg::MpcPlan p = good;
    p.nodes(0);
    check(p, PlanStatus::BadDimensions, "zero nodes");
  }
  {
    msg::MpcPlan p = good;
    p.has_gains(true);
    p.gain_nodes(2);
    p.gains().assign(static_cast<size_t>(l.nu()) * l.nx(), 0.0);  // one node's worth only
    check(p, PlanStatus::BadDimensions, "short gains");
  }
  {
    msg::MpcPlan p = good;
    p.x()[40] = nan;
    check(p, PlanStatus::NonFinite, "NaN in x");
  }
  {
    msg::MpcPlan p = good;
    p.u()[2 * l.nu() + 3] = std::numeric_limits<double>::infinity();
    check(p, PlanStatus::NonFinite, "inf in u");
  }
  {
    msg::MpcPlan p = good;
    p.has_gains(true);
    p.gain_nodes(1);
    p.gains().assign(static_cast<size_t>(l.nu()) * l.nx(), 0.0);
    p.gains()[17] = nan;
    check(p, PlanStatus::NonFinite, "NaN in gains");
  }
  {
    msg::MpcPlan p = good;
    p.dt(0.0);
    check(p, PlanStatus::NonFinite, "dt 0");
  }
  // Timing: beyond the horizon (0.2 s), older than max_age, ahead of the clock.
  WbcReference ref = WholeBodyController(AlmaC(), WbcConfig{}).MakeReference();
  ASSERT_EQ(a.Validate(ViewOf(good)), PlanStatus::Ok);
  EXPECT_EQ(a.Evaluate(ViewOf(good), kT0 + 200'000'001ull, nullptr, nullptr, ref), PlanStatus::Stale);
  EXPECT_EQ(a.Evaluate(ViewOf(good), kT0 - 60'000'000ull, nullptr, nullptr, ref), PlanStatus::FutureStamp);
  EXPECT_EQ(a.Evaluate(ViewOf(good), kT0 - 10'000'000ull, nullptr, nullptr, ref), PlanStatus::Ok);  // jitter
  PlanAdapterConfig short_age = DoorConfig();
  short_age.max_age_s = 0.05;
  PlanAdapter b(AlmaC(), short_age, kContacts);
  ASSERT_EQ(b.Validate(ViewOf(good)), PlanStatus::Ok);
  EXPECT_EQ(b.Evaluate(ViewOf(good), kT0 + 40'000'000ull, nullptr, nullptr, ref), PlanStatus::Ok);
  EXPECT_EQ(b.Evaluate(ViewOf(good), kT0 + 60'000'000ull, nullptr, nullptr, ref), PlanStatus::Stale);
}

TEST(PlanAdapter, ValidateEvaluateAndWbcUpdateAllocateNothing) {
  std::mt19937 rng(11);
  const Layout l = DoorLayout();
  msg::MpcPlan plan = MakePlan(l, rng);
  plan.has_gains(true);
  plan.gain_nodes(2);
  plan.gains().assign(static_cast<size_t>(2) * l.nu() * l.nx(), 1e-3);
  PlanAdapter a(AlmaC(), DoorConfig(), kContacts);
  WholeBodyController wbc(AlmaC(), WbcConfig{});
  WbcReference ref = wbc.MakeReference();
  WbcCommand cmd = wbc.MakeCommand();
  const model::Model& m = AlmaC();
  Eigen::VectorXd q = m.Neutral(), v = Eigen::VectorXd::Zero(m.nv());
  q(2) = 0.5;
  ASSERT_EQ(a.Validate(ViewOf(plan)), PlanStatus::Ok);
  ASSERT_EQ(a.Evaluate(ViewOf(plan), kT0 + 50'000'000ull, &q, &v, ref), PlanStatus::Ok);
  wbc.Update(q, v, ref, cmd);  // warm-up
  alma::testing::StartCountingAllocations();
  const PlanStatus valid = a.Validate(ViewOf(plan));
  const PlanStatus s1 = a.Evaluate(ViewOf(plan), kT0 + 50'000'000ull, &q, &v, ref);
  const PlanStatus s2 = a.Evaluate(ViewOf(plan), kT0 + 150'000'000ull, &q, &v, ref);
  wbc.Update(q, v, ref, cmd);
  const size_t allocations = alma::testing::StopCountingAllocations();
  EXPECT_EQ(valid, PlanStatus::Ok);
  EXPECT_EQ(s1, PlanStatus::Ok);
  EXPECT_EQ(s2, PlanStatus::Ok);
  EXPECT_EQ(allocations, 0u);
}

TEST(PlanAdapter, BadConfigurationNamesTheItem) {
  PlanAdapterConfig c = DoorConfig();
  c.manipulation_frames = {"NO_SUCH_FRAME"};
  try {
    PlanAdapter a(AlmaC(), c, kContacts);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("NO_SUCH_FRAME"), std::string::npos) << e.what();
  }
  c = DoorConfig();
  c.num_joints = 12;
  EXPECT_THROW(PlanAdapter(AlmaC(), c, kContacts), std::invalid_argument);
  c = DoorConfig();
  c.object_dofs = {0};
  EXPECT_THROW(PlanAdapter(AlmaC(), c, kContacts), std::invalid_argument);
  c = DoorConfig();
  c.previous_arm_velocities = 19;
  EXPECT_THROW(PlanAdapter(AlmaC(), c, kContacts), std::invalid_argument);
}

}  // namespace
}  // namespace alma::wbc
