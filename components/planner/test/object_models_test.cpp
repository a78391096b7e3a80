// Object models: gap (2.13)/(2.14), normal force (2.12), generalized force (2.18) and their derivatives.
#include "alma/planner/object_models.hpp"

#include <gtest/gtest.h>

#include <random>

namespace alma::planner {
namespace {

using Eigen::Vector3d;
using Eigen::VectorXd;

/// Stacks every scalar output of EvaluatePair for finite differences.
VectorXd Stack(const ObjectModel& m, const VectorXd& q, const VectorXd& v, const ContactKinematics& c) {
  PairQuantities p;
  ResizeFor(m.Dofs(), p);
  m.EvaluatePair(q.data(), v.data(), c, p);
  VectorXd out(3 + m.Dofs() + 3);
  out << p.gap, p.gap_rate, p.normal_force, p.generalized_force, p.frame_coordinates;
  return out;
}

void CheckPairDerivatives(const ObjectModel& m, std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  const int dofs = m.Dofs();
  VectorXd q(dofs), v(dofs);
  for (int i = 0; i < dofs; ++i) {
    q[i] = 0.3 * n(rng);
    v[i] = n(rng);
  }
  ContactKinematics c{Vector3d(0.8 + 0.1 * n(rng), 0.1 * n(rng), 0.9), Vector3d::Random(), Vector3d(5 * n(rng), 5 * n(rng), 5 * n(rng))};
  PairQuantities p;
  ResizeFor(dofs, p);
  m.EvaluatePair(q.data(), v.data(), c, p);
  // Analytic Jacobian rows in the same order as Stack(): columns q, v, r, rdot, f.
  const int cols = 2 * dofs + 9;
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(3 + dofs + 3, cols);
  J.block(0, 0, 1, dofs) = p.dgap_dq;
  J.block<1, 3>(0, 2 * dofs) = p.dgap_dr;
  J.block(1, 0, 1, dofs) = p.dgaprate_dq;
  J.block(1, dofs, 1, dofs) = p.dgaprate_dv;
  J.block<1, 3>(1, 2 * dofs) = p.dgaprate_dr;
  J.block<1, 3>(1, 2 * dofs + 3) = p.dgaprate_drdot;
  J.block(2, 0, 1, dofs) = p.dlambda_dq;
  J.block<1, 3>(2, 2 * dofs + 6) = p.dlambda_df;
  J.block(3, 0, dofs, dofs) = p.dQ_dq;
  J.block(3, 2 * dofs, dofs, 3) = p.dQ_dr;
  J.block(3, 2 * dofs + 6, dofs, 3) = p.dQ_df;
  J.block(3 + dofs, 0, 3, dofs) = p.dframe_dq;
  J.block<3, 3>(3 + dofs, 2 * dofs) = p.dframe_dr;
  const double h = 1e-6;
  for (int col = 0; col < cols; ++col) {
    VectorXd qp = q, qm = q, vp = v, vm = v;
    ContactKinematics cp = c, cm = c;
    auto bump = [&](double s, VectorXd& qq, VectorXd& vv, ContactKinematics& cc) {
      if (col < dofs) qq[col] += s;
      else if (col < 2 * dofs) vv[col - dofs] += s;
      else if (col < 2 * dofs + 3) cc.position[col - 2 * dofs] += s;
      else if (col < 2 * dofs + 6) cc.velocity[col - 2 * dofs - 3] += s;
      else cc.force[col - 2 * dofs - 6] += s;
    };
    bump(h, qp, vp, cp);
    bump(-h, qm, vm, cm);
    const VectorXd fd = (Stack(m, qp, vp, cp) - Stack(m, qm, vm, cm)) / (2 * h);
    for (int r = 0; r < fd.size(); ++r)
      EXPECT_NEAR(J(r, col), fd[r], 1e-6 * (1 + std::abs(fd[r]))) << ToString(m.Kind()) << " row " << r << " col " << col;
  }
}

TEST(ObjectModels, PairDerivativesMatchFiniteDifferences) {
  std::mt19937 rng(1);
  DoorParameters door;
  door.hinge_position = Vector3d(0.9, -0.45, 0);
  door.yaw = 1.57;
  BoxParameters box;
  for (int trial = 0; trial < 5; ++trial) {
    CheckPairDerivatives(*MakeDoor(door), rng);
    CheckPairDerivatives(*MakeBall(BallParameters{}), rng);
    CheckPairDerivatives(*MakeBox(box), rng);
  }
}

TEST(ObjectModels, DoorPushedFromTheRobotSideOpens) {
  // Door along +y from a hinge at (1, 0, 0): its normal y_O points to -x, towards a robot at the origin.
  DoorParameters d;
  d.hinge_position = Vector3d(1.0, 0.0, 0.0);
  d.yaw = M_PI / 2;
  d.thickness = 0.04;
  auto door = MakeDoor(d);
  PairQuantities p;
  ResizeFor(1, p);
  const double q = 0.0, v = 0.0;
  // Contact point 5 cm in front of the panel, 0.6 m from the hinge; the door pushes the robot back (-x).
  ContactKinematics c{Vector3d(1.0 - 0.02 - 0.05, 0.6, 1.0), Vector3d::Zero(), Vector3d(-10.0, 0.0, 0.0)};
  door->EvaluatePair(&q, &v, c, p);
  EXPECT_NEAR(p.gap, 0.05, 1e-12);
  EXPECT_NEAR(p.normal_force, 10.0, 1e-12);            // lambda >= 0: a push
  EXPECT_NEAR(p.generalized_force[0], 10.0 * 0.6, 1e-12);  // opens the door: Q = lambda * lever arm
  EXPECT_NEAR(p.frame_coordinates.x(), 0.6, 1e-12);
  // Free dynamics: spring about the rest angle, damping.
  d.stiffness = 5;
  FreeDynamics fd;
  ResizeFor(1, fd);
  const double q1 = 0.2, v1 = 0.1;
  MakeDoor(d)->EvaluateFree(&q1, &v1, fd);
  EXPECT_NEAR(fd.bias[0], 5 * 0.2 + d.damping * 0.1, 1e-12);
  EXPECT_NEAR(fd.inverse_mass(0, 0), 1.0 / (d.mass * (d.width * d.width / 3 + d.thickness * d.thickness / 12)), 1e-12);
}

TEST(ObjectModels, BallFallsUnderGravityAndIsPushedByMinusF) {
  auto ball = MakeBall(BallParameters{});
  FreeDynamics fd;
  ResizeFor(3, fd);
  const double q[3] = {0, 0, 1}, v[3] = {0, 0, 0};
  ball->EvaluateFree(q, v, fd);
  const Eigen::Vector3d a = fd.inverse_mass * (-fd.bias);
  EXPECT_NEAR(a.z(), -9.81, 1e-12);
  PairQuantities p;
  ResizeFor(3, p);
  ball->EvaluatePair(q, v, ContactKinematics{Vector3d(0, 0, 1), Vector3d::Zero(), Vector3d(0, 0, -2.0)}, p);
  EXPECT_NEAR(p.generalized_force[2], 2.0, 1e-12);  // the robot holds the ball up
  EXPECT_NEAR(p.gap, 0.0, 1e-12);
}

}  // namespace
}  // namespace alma::planner
