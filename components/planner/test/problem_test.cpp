// Derivatives of every dynamics, constraint and cost term of the contact-implicit OCP against central finite
// differences, on ALMA C with doors and a ball, in all gait modes and both contact models.
#include "alma/model/model.hpp"
#include "alma/planner/contact_implicit_problem.hpp"
#include "alma/planner/euler.hpp"
#include "alma/planner/scenario.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <random>

namespace alma::planner {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

/// Stacks [x_next; g; h; cost] for finite differences.
VectorXd Values(ContactImplicitProblem& p, int k, const VectorXd& x, const VectorXd& u, int* ne, int* ni) {
  ocp::StageApproximation a;
  test::Allocate(p.Dimensions(), a);
  EXPECT_TRUE(p.EvaluateStage(k, x, u, 0, a));
  *ne = a.num_equalities;
  *ni = a.num_inequalities;
  VectorXd out(x.size() + *ne + *ni + 1);
  out << a.x_next, a.g.head(*ne), a.h.head(*ni), a.cost;
  return out;
}

void CheckDerivatives(ContactImplicitProblem& p, const VectorXd& x, const VectorXd& u, int k, double tol) {
  const auto d = p.Dimensions();
  ocp::StageApproximation a;
  test::Allocate(d, a);
  ASSERT_TRUE(p.LinearizeStage(k, x, u, 0, a));
  int ne = 0, ni = 0;
  const VectorXd v0 = Values(p, k, x, u, &ne, &ni);
  ASSERT_EQ(ne, a.num_equalities);
  ASSERT_EQ(ni, a.num_inequalities);
  ASSERT_NEAR(v0(v0.size() - 1), a.cost, 1e-9 * (1 + std::abs(a.cost)));
  // Analytic Jacobian of the stacked values.
  MatrixXd Jx(v0.size(), d.nx), Ju(v0.size(), d.nu);
  Jx << a.A, a.C.topRows(ne), a.Hx.topRows(ni), a.q.transpose();
  Ju << a.B, a.D.topRows(ne), a.Hu.topRows(ni), a.r.transpose();
  const double h = 1e-6;
  auto check = [&](const MatrixXd& J, bool wrt_x) {
    const int n = wrt_x ? d.nx : d.nu;
    for (int i = 0; i < n; ++i) {
      VectorXd xp = x, xm = x, up = u, um = u;
      (wrt_x ? xp : up)[i] += h;
      (wrt_x ? xm : um)[i] -= h;
      int a1, a2, b1, b2;
      const VectorXd fd = (Values(p, k, xp, up, &a1, &a2) - Values(p, k, xm, um, &b1, &b2)) / (2 * h);
      ASSERT_EQ(a1, ne);
      ASSERT_EQ(a2, ni);
      for (int r = 0; r < fd.size(); ++r) {
        const double scale = 1.0 + std::abs(fd[r]) + std::abs(J(r, i));
        EXPECT_NEAR(J(r, i), fd[r], tol * scale)
            << (wrt_x ? "d/dx" : "d/du") << " column " << i << " row " << r << " (nx " << d.nx << ", ne " << ne
            << ", ni " << ni << ")";
      }
    }
  };
  check(Jx, true);
  check(Ju, false);
}

/// A random state near the nominal one, the arm end-effector close to the first door, random inputs.
void RandomPoint(ContactImplicitProblem& p, std::mt19937& rng, VectorXd& x, VectorXd& u) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Layout& l = p.layout();
  x = p.InitialState();
  for (int i = 0; i < 6; ++i) x[i] += 3.0 * n(rng);
  for (int i = 6; i < 12; ++i) x[i] += 0.05 * n(rng);
  for (int i = 0; i < l.NumJoints(); ++i) x[Layout::kJoints + i] += 0.1 * n(rng);
  for (int j = 0; j < l.NumObjects(); ++j)
    for (int i = 0; i < 2 * l.ObjectDofs(j); ++i) x[l.ObjectPosition(j) + i] += 0.2 * n(rng);
  for (int s = 0; s < l.NumPreviousArmVelocities(); ++s) x[l.PreviousArmVelocity() + s] += 0.3 * n(rng);
  u = p.StaticInput(0.0);
  for (int i = 0; i < l.nu(); ++i) u[i] += (i < l.JointVelocity() ? 10.0 : 0.3) * n(rng);
}

TEST(PlannerProblem, DimensionsFollowTheThesis) {
  // (2.2), (2.3): single door, arm EE: nx = 12 + 18 + 2 = 32, nu = 12 + 3 + 18 + 2 = 35.
  ContactImplicitProblem one(test::AlmaC(), test::DoorConfig({"ARM_EE"}, 1));
  EXPECT_EQ(one.Dimensions().nx, 32);
  EXPECT_EQ(one.Dimensions().nu, 35);
  // Two doors with arm EE and LF foot: n_cio = 4: nx = 34, nu = 12 + 12 + 18 + 8 = 50.
  ContactImplicitProblem two(test::AlmaC(), test::DoorConfig({"ARM_EE", "LF_FOOT"}, 2));
  EXPECT_EQ(two.Dimensions().nx, 34);
  EXPECT_EQ(two.Dimensions().nu, 50);
  EXPECT_EQ(two.layout().Pair(1, 1), 3);  // l(i, j) = j n_mp + i
}

TEST(PlannerProblem, DerivativesMatchFiniteDifferencesStance) {
  ContactImplicitProblem p(test::AlmaC(), test::DoorConfig({"ARM_EE", "ARM_ELBOW"}, 1));
  std::mt19937 rng(7);
  for (int trial = 0; trial < 3; ++trial) {
    VectorXd x, u;
    RandomPoint(p, rng, x, u);
    CheckDerivatives(p, x, u, 2, 2e-5);
  }
}

// The Scholtes bound phi lambda <= eps (planner.constraints.complementarity_bound) adds one row per planar pair.
TEST(PlannerProblem, DerivativesMatchFiniteDifferencesWithComplementarityBound) {
  PlannerConfig c = test::DoorConfig({"ARM_EE", "ARM_ELBOW"}, 1);
  const int without = ContactImplicitProblem(test::AlmaC(), c).Dimensions().max_inequalities;
  c.constraints.complementarity_bound = 0.02;
  ContactImplicitProblem p(test::AlmaC(), c);
  EXPECT_EQ(p.Dimensions().max_inequalities, without);  // sized for it either way (5 rows per pair at most)
  std::mt19937 rng(17);
  for (int trial = 0; trial < 3; ++trial) {
    VectorXd x, u;
    RandomPoint(p, rng, x, u);
    CheckDerivatives(p, x, u, 2, 2e-5);
  }
}

// The approach-speed term w exp(-phi / l) min(0, phidot)^2 and the penetration penalty of planar pairs.
TEST(PlannerProblem, DerivativesMatchFiniteDifferencesWithApproachSpeedTerm) {
  PlannerConfig c = test::DoorConfig({"ARM_EE", "ARM_ELBOW"}, 1);
  c.weights.approach_speed = 1e3;
  c.weights.approach_distance = 0.5;
  c.weights.penetration = 1e4;
  ContactImplicitProblem p(test::AlmaC(), c);
  std::mt19937 rng(29);
  int approaching = 0;
  for (int trial = 0; trial < 6; ++trial) {
    VectorXd x, u;
    RandomPoint(p, rng, x, u);
    std::vector<ContactImplicitProblem::PairDiagnostics> d;
    p.Diagnose(x, u, d);
    for (const auto& pair : d) approaching += pair.gap_rate < 0.0;
    CheckDerivatives(p, x, u, 2, 2e-5);
  }
  EXPECT_GT(approaching, 0) << "no sampled point exercised the term";
}

// The arm joint acceleration cost dt w |(v_a,k - v_a,prev) / dt|^2: the state carries v_a,prev (one entry per arm
// joint, after the objects), its next value is the node's arm velocity, and the measured arm velocities start it.
TEST(PlannerProblem, ArmJointAccelerationCostCarriesThePreviousArmVelocities) {
  PlannerConfig c;
  c.urdf_path = test::AlmaCUrdf();
  c.objects.push_back(test::Ball("ball"));
  c.horizon = 0.5;
  c.dt = 0.05;
  const int nx_without = ContactImplicitProblem(test::AlmaC(), c).Dimensions().nx;
  c.weights.arm_joint_acceleration = 0.01;
  ContactImplicitProblem p(test::AlmaC(), c);
  const Layout& l = p.layout();
  ASSERT_EQ(l.NumPreviousArmVelocities(), 6);
  EXPECT_EQ(p.Dimensions().nx, nx_without + 6);
  EXPECT_EQ(l.PreviousArmVelocity(), l.ObjectVelocity(0) + 3);
  EXPECT_EQ(PreviousArmVelocityCount(p.robot(), c), 6);
  std::mt19937 rng(41);
  VectorXd x, u;
  {  // derivatives on the door with two contact points (the ball's random points can make the cost row too large
     // for a 2e-5 finite-difference tolerance with or without this term)
    PlannerConfig door = test::DoorConfig({"ARM_EE", "ARM_ELBOW"}, 1);
    door.weights.arm_joint_acceleration = 0.01;
    ContactImplicitProblem pd(test::AlmaC(), door);
    ASSERT_EQ(pd.layout().NumPreviousArmVelocities(), 6);
    std::mt19937 rng_door(7);
    for (int trial = 0; trial < 3; ++trial) {
      RandomPoint(pd, rng_door, x, u);
      CheckDerivatives(pd, x, u, 2, 2e-5);
    }
  }
  RandomPoint(p, rng, x, u);
  // x_next's v_a,prev is u's arm velocities.
  ocp::StageApproximation a;
  test::Allocate(p.Dimensions(), a);
  ASSERT_TRUE(p.EvaluateStage(2, x, u, 0, a));
  for (int s = 0; s < 6; ++s)
    EXPECT_NEAR(a.x_next[l.PreviousArmVelocity() + s], u[l.JointVelocity() + p.ArmJoints()[s]], 1e-12);
  // The cost grows by w / dt (dv^2) when one arm joint's velocity jumps by dv against v_a,prev.
  for (int s = 0; s < 6; ++s) x[l.PreviousArmVelocity() + s] = u[l.JointVelocity() + p.ArmJoints()[s]];
  ASSERT_TRUE(p.EvaluateStage(2, x, u, 0, a));
  const double smooth = a.cost;
  x[l.PreviousArmVelocity() + 1] -= 2.0;
  ASSERT_TRUE(p.EvaluateStage(2, x, u, 0, a));
  EXPECT_NEAR(a.cost - smooth, 0.01 / 0.05 * 4.0, 1e-9);
  // A measured state starts v_a,prev at the measured arm joint velocities; a plant sets it from the applied input.
  VectorXd qd = VectorXd::LinSpaced(l.NumJoints(), -1.0, 1.0);
  const VectorXd xm = p.StateFromMeasurement(Eigen::Vector3d(0, 0, 0.55), Eigen::Quaterniond::Identity(),
                                             Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                             VectorXd::Zero(l.NumJoints()), qd, {VectorXd::Zero(3)}, {VectorXd::Zero(3)});
  for (int s = 0; s < 6; ++s) EXPECT_EQ(xm[l.PreviousArmVelocity() + s], qd[p.ArmJoints()[s]]);
  VectorXd xs = x;
  p.SetPreviousArmVelocities(u, xs);
  for (int s = 0; s < 6; ++s) EXPECT_EQ(xs[l.PreviousArmVelocity() + s], u[l.JointVelocity() + p.ArmJoints()[s]]);
}

TEST(PlannerProblem, ObjectReferenceRampsToTheTarget) {
  PlannerConfig c = test::DoorConfig({"ARM_EE"}, 1);
  c.objects[0].initial_position = VectorXd::Constant(1, 0.1);
  c.objects[0].target_position = VectorXd::Constant(1, 1.1);
  c.objects[0].target_speed = 0.5;
  ContactImplicitProblem p(test::AlmaC(), c);
  const TaskTargets& t = p.targets();
  EXPECT_DOUBLE_EQ(t.ObjectReference(0, 0, 0.0), 0.1);
  EXPECT_DOUBLE_EQ(t.ObjectReference(0, 0, 1.0), 0.6);
  EXPECT_DOUBLE_EQ(t.ObjectVelocityReference(0, 0, 1.0), 0.5);
  EXPECT_DOUBLE_EQ(t.ObjectReference(0, 0, 2.5), 1.1);  // arrived: the target, at rest
  EXPECT_DOUBLE_EQ(t.ObjectVelocityReference(0, 0, 2.5), 0.0);
  // A step (speed 0) is the target at all times.
  TaskTargets step = t;
  step.object_speed[0] = 0.0;
  EXPECT_DOUBLE_EQ(step.ObjectReference(0, 0, 0.0), 1.1);
  // A ramp restarted from elsewhere moves from there; a target behind the start ramps backwards.
  step.object_speed[0] = 1.0;
  step.object_start[0][0] = 1.5;
  step.object_start_time[0] = 2.0;
  EXPECT_DOUBLE_EQ(step.ObjectReference(0, 0, 2.2), 1.3);
  EXPECT_DOUBLE_EQ(step.ObjectVelocityReference(0, 0, 2.2), -1.0);
  p.SetTargets(step);
  step.object_start.clear();
  EXPECT_THROW(p.SetTargets(step), std::invalid_argument);
  // A delayed ramp holds the initial position until its start time.
  c.objects[0].target_start_time = 0.5;
  ContactImplicitProblem delayed(test::AlmaC(), c);
  EXPECT_DOUBLE_EQ(delayed.targets().ObjectReference(0, 0, 0.4), 0.1);
  EXPECT_DOUBLE_EQ(delayed.targets().ObjectVelocityReference(0, 0, 0.4), 0.0);
  EXPECT_DOUBLE_EQ(delayed.targets().ObjectReference(0, 0, 1.5), 0.6);
}

TEST(PlannerProblem, ObjectRampSettlesExponentially) {
  PlannerConfig c = test::DoorConfig({"ARM_EE"}, 1);
  c.objects[0].initial_position = VectorXd::Constant(1, 0.0);
  c.objects[0].target_position = VectorXd::Constant(1, 1.0);
  c.objects[0].target_speed = 0.5;
  c.objects[0].target_settle_time = 1.0;  // the last 0.5 rad approach exponentially, from t = 1 s
  ContactImplicitProblem p(test::AlmaC(), c);
  const TaskTargets& t = p.targets();
  EXPECT_DOUBLE_EQ(t.ObjectReference(0, 0, 0.5), 0.25);
  EXPECT_DOUBLE_EQ(t.ObjectVelocityReference(0, 0, 0.5), 0.5);
  EXPECT_NEAR(t.ObjectReference(0, 0, 1.0), 0.5, 1e-12);  // continuous at the switch, and its speed too
  EXPECT_NEAR(t.ObjectVelocityReference(0, 0, 1.0 + 1e-9), 0.5, 1e-6);
  for (const double time : {1.5, 2.0, 4.0}) {
    const double remaining = 1.0 - t.ObjectReference(0, 0, time);
    EXPECT_NEAR(remaining, 0.5 * std::exp(-(time - 1.0)), 1e-12);
    // Coast-consistent: a door with I / d = settle time released on the reference rests at the target.
    EXPECT_NEAR(t.ObjectReference(0, 0, time) + 1.0 * t.ObjectVelocityReference(0, 0, time), 1.0, 1e-12);
  }
}

TEST(PlannerProblem, DerivativesMatchFiniteDifferencesWithObjectRamp) {
  PlannerConfig c = test::DoorConfig({"ARM_EE"}, 1);
  c.objects[0].target_position = VectorXd::Constant(1, 1.5);
  c.objects[0].target_speed = 0.6;
  c.manipulation_radii = {0.025};
  ContactImplicitProblem p(test::AlmaC(), c);
  std::mt19937 rng(31);
  for (int trial = 0; trial < 3; ++trial) {
    VectorXd x, u;
    RandomPoint(p, rng, x, u);
    CheckDerivatives(p, x, u, 5, 2e-5);  // node 5 (t = 0.25 s): the ramp is under way
  }
}

TEST(PlannerProblem, DerivativesMatchFiniteDifferencesTrotTwoDoorsEndEffectorCost) {
  PlannerConfig c = test::DoorConfig({"ARM_EE", "LF_FOOT"}, 2);
  c.gait = "trot";
  c.weights.alpha = {1.0, 1.0, 1.0};
  ContactImplicitProblem p(test::AlmaC(), c);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 2; ++trial) {
    VectorXd x, u;
    RandomPoint(p, rng, x, u);
    CheckDerivatives(p, x, u, 1, 2e-5);  // t = 0.05: LF and RH swing
  }
}

TEST(PlannerProblem, DerivativesMatchFiniteDifferencesBallBothContactModels) {
  for (ContactModel model : {ContactModel::kComplementarity, ContactModel::kMultiPhase}) {
    PlannerConfig c;
    c.urdf_path = test::AlmaCUrdf();
    c.objects.push_back(test::Ball("ball"));
    c.contact_model = model;
    c.multi_phase_switch_time = 0.1;
    c.horizon = 0.5;
    c.dt = 0.05;
    ContactImplicitProblem p(test::AlmaC(), c);
    std::mt19937 rng(3);
    VectorXd x, u;
    RandomPoint(p, rng, x, u);
    CheckDerivatives(p, x, u, 0, 2e-5);  // closed (multi-phase)
    CheckDerivatives(p, x, u, 5, 2e-5);  // open (multi-phase)
  }
}

TEST(PlannerProblem, TerminalCostGradient) {
  // Includes the rest terms: coasting angle of a spring-less door and the ballistic landing point of a ball.
  PlannerConfig c = test::DoorConfig();
  c.objects[0].door.stiffness = 0.0;
  c.objects.push_back(test::Ball("ball"));
  c.weights.alpha = {1.0, 1.0, 1.0};
  ContactImplicitProblem p(test::AlmaC(), c);
  std::mt19937 rng(5);
  VectorXd x, u;
  RandomPoint(p, rng, x, u);
  ocp::TerminalApproximation t;
  t.q.setZero(x.size());
  t.Q.setZero(x.size(), x.size());
  ASSERT_TRUE(p.LinearizeTerminal(x, 0, t));
  for (int i = 0; i < x.size(); ++i) {
    VectorXd xp = x, xm = x;
    xp[i] += 1e-6;
    xm[i] -= 1e-6;
    ocp::TerminalValues a, b;
    p.EvaluateTerminal(xp, 0, a);
    p.EvaluateTerminal(xm, 0, b);
    EXPECT_NEAR(t.q[i], (a.cost - b.cost) / 2e-6, 1e-4 * (1 + std::abs(t.q[i])));
  }
}

TEST(PlannerProblem, BadConfigIsAClearError) {
  auto expect_error = [](PlannerConfig c, const std::string& needle) {
    try {
      ContactImplicitProblem p(test::AlmaC(), c);
      FAIL() << "expected an error containing '" << needle << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  PlannerConfig c = test::DoorConfig({"ARM_HAND_TIP"});
  expect_error(c, "manipulation contact frame 'ARM_HAND_TIP' does not exist");
  c = test::DoorConfig();
  c.objects[0].door.mass = 0.0;
  expect_error(c, "object 'door0': mass must be > 0");
  c = test::DoorConfig();
  c.objects[0].target_position = Eigen::VectorXd::Zero(2);
  expect_error(c, "target_position has 2 entries, expected 1");
  c = test::DoorConfig();
  c.nominal_joints = Eigen::VectorXd::Zero(12);
  expect_error(c, "nominal_joints has 12 entries, the robot has 18 joints");
}

}  // namespace
}  // namespace alma::planner

namespace alma::planner {
namespace {
TEST(PlannerProblem, StateFromMeasurementRoundTrip) {
  // A measured state built from a planner state (pose, twist from (2.6), joints, objects) maps back to it.
  ContactImplicitProblem p(test::AlmaC(), test::DoorConfig());
  std::mt19937 rng(9);
  Eigen::VectorXd x, u;
  RandomPoint(p, rng, x, u);
  const Eigen::Vector3d e = x.segment<3>(Layout::kBaseEuler);
  const Eigen::Quaterniond quat(RotationZyx<double>(e));
  // Base twist that the planner's dynamics (2.6) implies for (h, v_j): read it from the flow map.
  Eigen::VectorXd xdot;
  ASSERT_TRUE(p.Flow(0.0, x, u, xdot));
  const Eigen::Vector3d v = xdot.segment<3>(Layout::kBasePosition);
  const Eigen::Vector3d w = EulerRateToOmega<double>(e) * xdot.segment<3>(Layout::kBaseEuler);
  const int na = p.layout().NumJoints();
  const Eigen::VectorXd qd = u.segment(p.layout().JointVelocity(), na);
  const Eigen::VectorXd back = p.StateFromMeasurement(
      x.segment<3>(Layout::kBasePosition), quat, v, w, x.segment(Layout::kJoints, na), qd,
      {x.segment(p.layout().ObjectPosition(0), 1)}, {x.segment(p.layout().ObjectVelocity(0), 1)});
  EXPECT_LT((back - x).cwiseAbs().maxCoeff(), 1e-9) << (back - x).transpose();
}
}  // namespace
}  // namespace alma::planner

// Thesis 3.2, fig. 3.5: trot, then paw-up from the switch time on (the lifted foot rises from there).
TEST(PlannerGait, SwitchFromTrotToPawUp) {
  alma::planner::Gait gait = alma::planner::Gait::Trot(0.35, 0.08);
  gait.SwitchAt(2.0, alma::planner::Gait::PawUp(0, 0.15, 0.3));
  EXPECT_EQ(gait.Name(), "trot then paw_up_lf");
  EXPECT_DOUBLE_EQ(gait.SwitchTime(), 2.0);
  // Before the switch: the trot (LF+RH swing first).
  EXPECT_FALSE(gait.Stance(0.1)[0]);
  EXPECT_TRUE(gait.Stance(0.1)[1]);
  EXPECT_TRUE(gait.Stance(0.45)[0]);
  // After: LF up, the others down, the lift starting at the switch.
  for (double t : {2.0, 2.5, 5.0}) {
    const auto s = gait.Stance(t);
    EXPECT_FALSE(s[0]);
    EXPECT_TRUE(s[1] && s[2] && s[3]) << t;
  }
  EXPECT_GT(gait.SwingNormalVelocity(0, 2.1), 0.0);
  EXPECT_DOUBLE_EQ(gait.SwingNormalVelocity(0, 2.4), 0.0);  // raised within 0.3 s, then held
  EXPECT_THROW(gait.SwitchAt(std::numeric_limits<double>::infinity(), alma::planner::Gait::Stance()), std::invalid_argument);
}

TEST(PlannerGait, ScenarioGaitSwitchIsReadAndChecked) {
  const auto s = alma::planner::LoadScenario("trot_in_place", {"planner.gait_switch={time: 3.0, to: paw_up_lf}"});
  EXPECT_DOUBLE_EQ(s.planner.gait_switch_time, 3.0);
  EXPECT_EQ(s.planner.gait_switch_to, "paw_up_lf");
  EXPECT_THROW(alma::planner::LoadScenario("trot_in_place", {"planner.gait_switch={time: 3.0, to: gallop}"}),
               alma::planner::ScenarioError);
  EXPECT_THROW(alma::planner::LoadScenario("trot_in_place", {"planner.gait_switch={to: paw_up_lf}"}), alma::planner::ScenarioError);
}

TEST(PlannerWeights, ManipulationForceScaleIsPerContactPoint) {
  const auto s = alma::planner::LoadScenario(
      "door_push_three_contacts", {"planner.weights.manipulation_force_scale=[10, 1, 0.5]"});
  ASSERT_EQ(s.planner.weights.manipulation_force_scale.size(), 3u);
  EXPECT_DOUBLE_EQ(s.planner.weights.manipulation_force_scale[0], 10.0);
  EXPECT_THROW(alma::planner::LoadScenario("door_push_three_contacts",
                                           {"planner.weights.manipulation_force_scale=[10, 1]"}),
               alma::planner::ScenarioError);
  EXPECT_THROW(alma::planner::LoadScenario("door_push_three_contacts",
                                           {"planner.weights.manipulation_force_scale=[-1, 1, 1]"}),
               alma::planner::ScenarioError);
}
