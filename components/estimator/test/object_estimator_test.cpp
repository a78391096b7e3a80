// Open-loop object estimator: the planner's door and ball models integrated under scripted contact forces,
// against closed-form solutions and an independently integrated door ODE (thesis 3.1).
#include "alma/testing/allocation_counter.hpp"
#include "alma/estimator/object_estimator.hpp"

#include "arm_jacobians.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <cmath>
#include <limits>

namespace alma::estimator {
namespace {

using Eigen::Vector3d;
using Vec = ObjectEstimator::Vector;

Vec Scalar(double x) {
  Vec v(1);
  v[0] = x;
  return v;
}

planner::DoorParameters TestDoor() {
  planner::DoorParameters p;
  p.hinge_position = Vector3d(1.2, 0.5, 0.0);
  p.yaw = 0.7;
  p.mass = 10.0;
  p.width = 0.9;
  p.thickness = 0.04;
  p.stiffness = 20.0;
  p.damping = 2.0;
  p.rest_angle = 0.05;
  return p;
}

TEST(ObjectEstimator, FreeDoorMatchesTheClosedFormDampedOscillation) {
  const planner::DoorParameters p = TestDoor();
  const double I = p.HingeInertia();
  const double w0 = std::sqrt(p.stiffness / I), zeta = p.damping / (2.0 * std::sqrt(p.stiffness * I));
  const double wd = w0 * std::sqrt(1.0 - zeta * zeta);
  const double e0 = 0.3 - p.rest_angle;  // initial deflection from rest, at rest
  auto theta = [&](double t) {
    return p.rest_angle + std::exp(-zeta * w0 * t) * (e0 * std::cos(wd * t) + zeta * w0 * e0 / wd * std::sin(wd * t));
  };
  for (const auto integrator : {ObjectIntegrator::kRk4, ObjectIntegrator::kSemiImplicitEuler}) {
    ObjectEstimator est(planner::MakeDoor(p), 1.0 / 400.0, integrator);
    est.Reset(Scalar(0.3), Scalar(0.0));
    double max_err = 0.0;
    for (int k = 1; k <= 800; ++k) {
      ASSERT_EQ(est.Step(nullptr, 0), EstimatorStatus::kOk);
      max_err = std::max(max_err, std::abs(est.q()[0] - theta(k * est.dt())));
    }
    if (integrator == ObjectIntegrator::kRk4) {
      EXPECT_LT(max_err, 1e-8);
    } else {
      EXPECT_LT(max_err, 5e-3);  // first order
      EXPECT_GT(max_err, 1e-6);
    }
  }
}

/// Independent door ODE (3.1): I theta_dd = -k (theta - theta_rest) - d theta_d + s lambda, lambda the normal
/// force of a push at distance s from the hinge, integrated by a fine RK4 of its own.
struct DoorOde {
  double I, k, d, rest;
  double Acc(double th, double thd, double torque) const { return (-k * (th - rest) - d * thd + torque) / I; }
  void Step(double h, double torque, double& th, double& thd) const {
    const double a1 = Acc(th, thd, torque), v1 = thd;
    const double a2 = Acc(th + 0.5 * h * v1, thd + 0.5 * h * a1, torque), v2 = thd + 0.5 * h * a1;
    const double a3 = Acc(th + 0.5 * h * v2, thd + 0.5 * h * a2, torque), v3 = thd + 0.5 * h * a2;
    const double a4 = Acc(th + h * v3, thd + h * a3, torque), v4 = thd + h * a3;
    th += h / 6.0 * (v1 + 2 * v2 + 2 * v3 + v4);
    thd += h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4);
  }
};

TEST(ObjectEstimator, PushedDoorMatchesAnIndependentlyIntegratedOde) {
  const planner::DoorParameters p = TestDoor();
  const double dt = 1.0 / 400.0;
  ObjectEstimator est(planner::MakeDoor(p), dt);
  est.Reset(Scalar(0.0), Scalar(0.0));
  const DoorOde ode{p.HingeInertia(), p.stiffness, p.damping, p.rest_angle};
  double th = 0.0, thd = 0.0;
  const double s = 0.7;                              // contact 0.7 m from the hinge
  const double lambda[] = {0.0, 15.0, 30.0, 5.0, 20.0, 0.0, 10.0, 25.0};  // N, 0.25 s each
  double max_err = 0.0;
  for (int k = 0; k < 800; ++k) {
    const double l = lambda[k / 100];
    // The robot's hand on the door surface (from the current estimate), pushing along -y_O: the force on the
    // robot is +lambda y_O.
    const double angle = p.yaw - est.q()[0];
    const Vector3d x_o(std::cos(angle), std::sin(angle), 0.0), y_o(-std::sin(angle), std::cos(angle), 0.0);
    planner::ContactKinematics c;
    c.position = p.hinge_position + s * x_o + 0.5 * p.thickness * y_o + Vector3d(0, 0, 1.0);
    c.velocity = -s * est.v()[0] * y_o;
    c.force = l * y_o;
    ASSERT_EQ(est.Step(&c, 1), EstimatorStatus::kOk);
    for (int j = 0; j < 20; ++j) ode.Step(dt / 20.0, s * l, th, thd);
    max_err = std::max(max_err, std::abs(est.q()[0] - th));
    max_err = std::max(max_err, 0.1 * std::abs(est.v()[0] - thd));
  }
  EXPECT_GT(th, 0.1);  // the push opened the door (theta > 0 away from the robot)
  EXPECT_LT(max_err, 1e-8);
  EXPECT_NEAR(est.q()[0], th, 1e-8);
}

TEST(ObjectEstimator, GatedContactsFarFromTheDoorDoNotAct) {
  const planner::DoorParameters p = TestDoor();
  ObjectEstimator gated(planner::MakeDoor(p), 0.0025), ungated(planner::MakeDoor(p), 0.0025);
  gated.SetContactGate(0.02);
  for (auto* e : {&gated, &ungated}) e->Reset(Scalar(p.rest_angle), Scalar(0.0));
  const Vector3d x_o(std::cos(p.yaw - p.rest_angle), std::sin(p.yaw - p.rest_angle), 0.0);
  const Vector3d y_o(-x_o.y(), x_o.x(), 0.0);
  planner::ContactKinematics far;  // 0.5 m in front of the panel
  far.position = p.hinge_position + 0.6 * x_o + 0.5 * y_o + Vector3d(0, 0, 1.0);
  far.velocity.setZero();
  far.force = 20.0 * y_o;
  for (int k = 0; k < 100; ++k) {
    ASSERT_EQ(gated.Step(&far, 1), EstimatorStatus::kOk);
    ASSERT_EQ(ungated.Step(&far, 1), EstimatorStatus::kOk);
  }
  EXPECT_NEAR(gated.q()[0], p.rest_angle, 1e-12);
  EXPECT_GT(ungated.q()[0], p.rest_angle + 0.01);
  planner::ContactKinematics beside = far;  // on the panel's plane but beyond its free edge
  beside.position = p.hinge_position + 1.2 * x_o + 0.5 * p.thickness * y_o + Vector3d(0, 0, 1.0);
  for (int k = 0; k < 100; ++k) ASSERT_EQ(gated.Step(&beside, 1), EstimatorStatus::kOk);
  EXPECT_NEAR(gated.q()[0], p.rest_angle, 1e-12);
  planner::ContactKinematics touching = far;
  touching.position = p.hinge_position + 0.6 * x_o + 0.5 * p.thickness * y_o + Vector3d(0, 0, 1.0);
  for (int k = 0; k < 100; ++k) ASSERT_EQ(gated.Step(&touching, 1), EstimatorStatus::kOk);
  EXPECT_GT(gated.q()[0], p.rest_angle + 0.01);
}

// A planar contact is frictionless and only pushes (2.12): a pull (the arm's own acceleration read as a force while
// it retracts near the panel) and the tangential part of a force do not act on the door.
TEST(ObjectEstimator, DoorContactOnlyPushesAlongItsNormal) {
  const planner::DoorParameters p = TestDoor();
  ObjectEstimator est(planner::MakeDoor(p), 0.0025), reference(planner::MakeDoor(p), 0.0025);
  for (auto* e : {&est, &reference}) e->Reset(Scalar(p.rest_angle), Scalar(0.0));
  const Vector3d x_o(std::cos(p.yaw - p.rest_angle), std::sin(p.yaw - p.rest_angle), 0.0);
  const Vector3d y_o(-x_o.y(), x_o.x(), 0.0);
  planner::ContactKinematics c;
  c.velocity.setZero();
  c.position = p.hinge_position + 0.6 * x_o + 0.5 * p.thickness * y_o + Vector3d(0, 0, 1.0);  // on the face
  c.force = -20.0 * y_o;  // a pull: the robot would be drawn towards the door
  for (int k = 0; k < 100; ++k) ASSERT_EQ(est.Step(&c, 1), EstimatorStatus::kOk);
  EXPECT_NEAR(est.q()[0], p.rest_angle, 1e-12);
  // A push on the face, with and without a tangential part along the panel and up (panel axes of each estimate).
  for (int k = 0; k < 100; ++k) {
    for (auto* e : {&est, &reference}) {
      const double angle = p.yaw - e->q()[0];
      const Vector3d xo(std::cos(angle), std::sin(angle), 0.0), yo(-std::sin(angle), std::cos(angle), 0.0);
      planner::ContactKinematics push = c;
      push.position = p.hinge_position + 0.6 * xo + 0.5 * p.thickness * yo + Vector3d(0, 0, 1.0);
      push.force = 20.0 * yo + (e == &est ? Vector3d(15.0 * xo + Vector3d(0, 0, 10.0)) : Vector3d::Zero());
      ASSERT_EQ(e->Step(&push, 1), EstimatorStatus::kOk);
    }
  }
  EXPECT_GT(reference.q()[0], p.rest_angle + 0.01);
  EXPECT_NEAR(est.q()[0], reference.q()[0], 1e-12);
}

TEST(ForceEquation, ResolveAlongKeepsWhatTheJacobianSeesAndPutsTheRestAlongTheDirection) {
  // Full rank (ARM_EE, six joints): the direction does not matter, A^-1 b.
  Eigen::Matrix<double, 3, 6> J;
  J << 0.3, -0.1, 0.2, 0.0, 0.1, 0.05,  //
      0.1, 0.4, -0.2, 0.1, 0.0, 0.02,   //
      -0.2, 0.1, 0.3, 0.05, 0.1, 0.0;
  const Vector3d f(-12.0, 3.0, 8.0);
  ForceEquation full{J, J.transpose() * f, true};
  EXPECT_LT((ResolveAlong(full, Vector3d(0, 1, 0)) - f).norm(), 1e-4);
  // Rank two (ARM_ELBOW: the two shoulder columns): the minimum-norm force misses the push; along its true
  // direction the resolution recovers it.
  Eigen::Matrix<double, 3, 6> Je = Eigen::Matrix<double, 3, 6>::Zero();
  Je.col(0) << 0.0, 0.32, 0.0;    // SH_ROT: z x r
  Je.col(1) << 0.31, 0.0, -0.32;  // SH_FLE: y x r
  const Vector3d push(-12.3, 0.0, 9.8);  // normal -x plus friction up, as Bullet measured on the elbow
  ForceEquation elbow{Je, Je.transpose() * push, true};
  const Vector3d min_norm = (elbow.A() + 1e-9 * Eigen::Matrix3d::Identity()).ldlt().solve(elbow.b());
  EXPECT_GT(std::abs(min_norm.x() - push.x()), 1.0);
  EXPECT_LT((ResolveAlong(elbow, push.normalized()) - push).norm(), 1e-3);
  // A direction in the unobserved plane cannot be resolved; bad input gives zero.
  ForceEquation none;
  none.valid = true;
  EXPECT_TRUE(ResolveAlong(none, Vector3d(1, 0, 0)).isZero());
  ForceEquation bad = elbow;
  bad.tau[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(ResolveAlong(bad, Vector3d(1, 0, 0)).isZero());
}

TEST(ForceEquation, SharedArmForcesSplitOneTorqueBetweenTwoFrames) {
  // End-effector and elbow push at once (fig. 3.12 (c)): one arm torque. The end-effector's Jacobian sees every
  // direction (a free force, here with a tangential part), the elbow's two shoulder columns do not (a push along
  // its direction).
  const Eigen::Matrix<double, 3, 6> Jee = test_jacobians::EndEffector(), Jel = test_jacobians::Elbow();
  const Vector3d d(-1.0, 0.0, 0.0), f_ee(-12.0, 2.0, 3.0);
  const Eigen::Matrix<double, 6, 1> tau = Jee.transpose() * f_ee + Jel.transpose() * (7.0 * d);
  const ForceEquation ee{Jee, tau, true}, elbow{Jel, tau, true};
  EXPECT_TRUE(SeesEveryDirection(ee));
  EXPECT_FALSE(SeesEveryDirection(elbow));
  const ForceEquation* eqs[2] = {&ee, &elbow};
  const Vector3d dirs[2] = {d, d};
  Vector3d f[2];
  ASSERT_TRUE(SharedArmForces(eqs, dirs, 2, f));
  EXPECT_LT((f[0] - f_ee).norm(), 1e-5);
  EXPECT_LT((f[1] - 7.0 * d).norm(), 1e-5);
  // Only the end-effector pushes: the elbow's push is zero, never negative.
  const Eigen::Matrix<double, 6, 1> tau_ee = Jee.transpose() * f_ee - Jel.transpose() * (3.0 * d);
  const ForceEquation ee_only{Jee, tau_ee, true}, elbow_same{Jel, tau_ee, true};
  const ForceEquation* eqs2[2] = {&ee_only, &elbow_same};
  ASSERT_TRUE(SharedArmForces(eqs2, dirs, 2, f));
  EXPECT_GT(f[0].norm(), 1.0);
  EXPECT_TRUE(f[1].isZero());
  EXPECT_FALSE(SharedArmForces(eqs, dirs, 0, f));
  EXPECT_FALSE(SharedArmForces(eqs, dirs, kMaxPushes + 1, f));
}

TEST(ObjectEstimator, ElbowPushIsResolvedAlongTheNormalAndTheFriction) {
  // A frame that sees the push only through two joints (ARM_ELBOW): its minimum-norm force under-reads the door's
  // push; with the ForceEquation and the panel's friction the estimate follows a reference pushed by the true
  // normal force. The contact slides down the panel, so friction on the robot points up.
  const planner::DoorParameters p = TestDoor();
  const double mu = 0.8;
  ObjectEstimator resolved(planner::MakeDoor(p), 0.0025), min_norm(planner::MakeDoor(p), 0.0025),
      reference(planner::MakeDoor(p), 0.0025);
  resolved.SetContactFriction(mu);
  for (auto* e : {&resolved, &min_norm, &reference}) e->Reset(Scalar(p.rest_angle), Scalar(0.0));
  for (int k = 0; k < 200; ++k) {
    for (auto* e : {&resolved, &min_norm, &reference}) {
      const double angle = p.yaw - e->q()[0];
      const Vector3d xo(std::cos(angle), std::sin(angle), 0.0), yo(-std::sin(angle), std::cos(angle), 0.0);
      planner::ContactKinematics c;
      c.position = p.hinge_position + 0.6 * xo + 0.5 * p.thickness * yo + Vector3d(0, 0, 1.0);
      c.velocity = Vector3d(0, 0, -0.05);                       // sliding down the panel
      const Vector3d truth = 20.0 * yo + mu * 20.0 * Vector3d::UnitZ();  // normal + friction against the slide
      Eigen::Matrix<double, 3, 6> J = Eigen::Matrix<double, 3, 6>::Zero();
      J.col(0) = 0.4 * xo;                                  // one joint moves the point along the panel
      J.col(1) = 0.3 * (-yo + Vector3d::UnitZ()).normalized();  // one into the panel and up
      const ForceEquation eq{J, J.transpose() * truth, true};
      c.force = (eq.A() + 1e-9 * Eigen::Matrix3d::Identity()).ldlt().solve(eq.b());  // what StateEstimator publishes
      if (e == &reference) c.force = 20.0 * yo;
      ASSERT_EQ(e->Step(&c, 1, 0.0, nullptr, e == &resolved ? &eq : nullptr), EstimatorStatus::kOk);
    }
  }
  const double opened = reference.q()[0] - p.rest_angle;
  EXPECT_GT(opened, 0.01);
  EXPECT_NEAR(resolved.q()[0] - p.rest_angle, opened, 1e-3 * opened);
  EXPECT_GT(std::abs(min_norm.q()[0] - p.rest_angle - opened), 0.2 * opened);
  EXPECT_THROW(resolved.SetContactFriction(-0.1), std::invalid_argument);
  EXPECT_THROW(resolved.SetContactFriction(std::numeric_limits<double>::infinity()), std::invalid_argument);
}

TEST(ObjectEstimator, MirroredDoorGatesOnTheOtherSide) {
  const planner::DoorParameters p = TestDoor();
  ObjectEstimator est(planner::MakeDoor(p), 0.0025);
  est.SetContactGate(0.02);
  est.SetMirroredContactSide(true);
  est.Reset(Scalar(p.rest_angle), Scalar(0.0));
  const Vector3d x_o(std::cos(p.yaw - p.rest_angle), std::sin(p.yaw - p.rest_angle), 0.0);
  const Vector3d y_o(-x_o.y(), x_o.x(), 0.0);
  planner::ContactKinematics c;
  c.velocity.setZero();
  c.position = p.hinge_position + 0.6 * x_o + 0.5 * p.thickness * y_o + Vector3d(0, 0, 1.0);  // +y_O face
  c.force = 20.0 * y_o;
  for (int k = 0; k < 100; ++k) ASSERT_EQ(est.Step(&c, 1), EstimatorStatus::kOk);
  EXPECT_NEAR(est.q()[0], p.rest_angle, 1e-12);  // the +y_O face is 2 t away from the mirrored robot side
  c.position = p.hinge_position + 0.6 * x_o - 0.5 * p.thickness * y_o + Vector3d(0, 0, 1.0);  // -y_O face
  c.force = -20.0 * y_o;  // the door pushes the robot back along -y_O
  for (int k = 0; k < 100; ++k) ASSERT_EQ(est.Step(&c, 1), EstimatorStatus::kOk);
  EXPECT_LT(est.q()[0], p.rest_angle - 0.01);  // theta_planner < 0: the mirrored door opens away from the robot
}

// Non-penetration (2.13) as a measurement: a robot sphere inside the estimated panel moves the door until the
// panel touches the sphere, and the door's closing velocity goes.
TEST(ObjectEstimator, SphereInsideThePanelOpensTheDoorUntilItTouches) {
  const planner::DoorParameters p = TestDoor();
  ObjectEstimator est(planner::MakeDoor(p), 0.0025);
  est.Reset(Scalar(p.rest_angle), Scalar(-0.3));  // closing
  const Vector3d x_o(std::cos(p.yaw - p.rest_angle), std::sin(p.yaw - p.rest_angle), 0.0);
  const Vector3d y_o(-x_o.y(), x_o.x(), 0.0);
  const double radius = 0.03;
  const Vector3d up(0.0, 0.0, 0.5);
  // The sphere's centre 2 cm off the +y_O face: 1 cm deep. Touching means the panel turns by about 0.01 / 0.6.
  const Vector3d centre = p.hinge_position + 0.6 * x_o + (0.5 * p.thickness + 0.02) * y_o + up;
  EXPECT_TRUE(est.KeepOutOfPanel(centre, radius));
  const planner::ContactKinematics touching{centre, Vector3d::Zero(), Vector3d::Zero()};
  EXPECT_NEAR(est.ContactGap(touching), radius, 1e-6);
  EXPECT_NEAR(est.q()[0] - p.rest_angle, std::asin(0.01 / 0.6), 1e-3);
  EXPECT_NEAR(est.v()[0], 0.0, 1e-12);
  // Touching, not deeper: nothing moves, an opening velocity stays.
  const Vec opened = est.q();
  est.Reset(opened, Scalar(0.4));
  EXPECT_FALSE(est.KeepOutOfPanel(centre, radius));
  EXPECT_EQ(est.q()[0], opened[0]);
  EXPECT_EQ(est.v()[0], 0.4);
  // A sphere beyond the free edge, past the panel's mid-plane (the other side) or with bad input bounds nothing.
  est.Reset(Scalar(p.rest_angle), Scalar(0.0));
  EXPECT_FALSE(est.KeepOutOfPanel(p.hinge_position + 1.0 * x_o + up, radius));
  EXPECT_FALSE(est.KeepOutOfPanel(p.hinge_position + 0.6 * x_o - 0.005 * y_o + up, radius));
  EXPECT_FALSE(est.KeepOutOfPanel(centre, std::numeric_limits<double>::quiet_NaN()));
  EXPECT_FALSE(est.KeepOutOfPanel(centre, -0.01));
  EXPECT_EQ(est.q()[0], p.rest_angle);
  // Near the hinge (lever below kMinLever) a sphere says little about the angle: no bound.
  EXPECT_FALSE(est.KeepOutOfPanel(p.hinge_position + 0.05 * x_o + up, radius));
  EXPECT_EQ(est.q()[0], p.rest_angle);
  // A sphere 6.5 cm deep (an outlier: the spheres move little per step) turns the door by kMaxStep only.
  EXPECT_TRUE(est.KeepOutOfPanel(p.hinge_position + 0.6 * x_o + 0.005 * y_o + up, 0.05));
  EXPECT_NEAR(est.q()[0] - p.rest_angle, ObjectEstimator::kMaxStep, 1e-12);
  est.Reset(Scalar(p.rest_angle), Scalar(0.0));
  // The mirrored side: a sphere in the -y_O face opens the door the other way.
  est.SetMirroredContactSide(true);
  EXPECT_TRUE(est.KeepOutOfPanel(p.hinge_position + 0.6 * x_o - (0.5 * p.thickness + 0.02) * y_o + up, radius));
  EXPECT_NEAR(est.q()[0] - p.rest_angle, -std::asin(0.01 / 0.6), 1e-3);
  // Not a door: no panel.
  ObjectEstimator ball(planner::MakeBall(planner::BallParameters{}), 0.01);
  EXPECT_FALSE(ball.KeepOutOfPanel(Vector3d::Zero(), radius));
  // No allocation.
  est.SetMirroredContactSide(false);
  alma::testing::StartCountingAllocations();
  for (int k = 0; k < 100; ++k) {
    est.Reset(Scalar(p.rest_angle), Scalar(-0.3));
    est.KeepOutOfPanel(centre, radius);
  }
  EXPECT_EQ(alma::testing::StopCountingAllocations(), 0u);
}

TEST(ObjectEstimator, BallUnderGravityAndAPull) {
  planner::BallParameters bp;
  bp.mass = 0.5;
  ObjectEstimator est(planner::MakeBall(bp), 0.01);
  Vec q(3), v(3);
  q << 0.0, 0.0, 1.0;
  v << 0.2, 0.0, 0.0;
  est.Reset(q, v);
  // The robot holds the ball with an upward force on the ball of 0.5 * 9.81 * 0.5 (the force on the robot is the
  // opposite): the ball falls at g / 2.
  planner::ContactKinematics c;
  c.position = Vector3d(0, 0, 1.0);
  c.velocity.setZero();
  c.force = Vector3d(0, 0, -0.5 * bp.mass * 9.81);
  // 0.3 s: the ball stays above the model's ground contact (z > radius).
  for (int k = 0; k < 30; ++k) ASSERT_EQ(est.Step(&c, 1), EstimatorStatus::kOk);
  EXPECT_NEAR(est.q()[0], 0.2 * 0.3, 1e-9);
  EXPECT_NEAR(est.q()[2], 1.0 - 0.5 * (0.5 * 9.81) * 0.09, 1e-9);
  EXPECT_NEAR(est.v()[2], -0.5 * 9.81 * 0.3, 1e-9);
}

TEST(ObjectEstimator, NonFiniteContactIsRejectedAndStepDoesNotAllocate) {
  ObjectEstimator est(planner::MakeDoor(TestDoor()), 0.0025);
  est.Reset(Scalar(0.2), Scalar(0.1));
  planner::ContactKinematics c;
  c.position = Vector3d(1.5, 0.9, 1.0);
  c.velocity.setZero();
  c.force = Vector3d(std::numeric_limits<double>::quiet_NaN(), 0, 0);
  EXPECT_EQ(est.Step(&c, 1), EstimatorStatus::kBadInput);
  EXPECT_EQ(est.q()[0], 0.2);
  EXPECT_EQ(est.v()[0], 0.1);
  EXPECT_EQ(est.Step(nullptr, 1), EstimatorStatus::kBadInput);
  c.force = Vector3d(0, 10, 0);
  alma::testing::StartCountingAllocations();
  for (int k = 0; k < 100; ++k) est.Step(&c, 1);
  EXPECT_EQ(alma::testing::StopCountingAllocations(), 0u);
  EXPECT_THROW(ObjectEstimator(planner::MakeDoor(TestDoor()), 0.0), std::invalid_argument);
  EXPECT_THROW(ObjectEstimator(nullptr, 0.01), std::invalid_argument);
}

}  // namespace
}  // namespace alma::estimator
