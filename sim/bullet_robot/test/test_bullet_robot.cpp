// BulletRobot against analytic rigid-body dynamics: pendulums, a free body (Newton-Euler), FD consistency.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/Eigenvalues>

#include <cmath>
#include <random>
#include <sstream>

#include "alma/sim/bullet_robot.hpp"

#include <BulletDynamics/Featherstone/btMultiBody.h>

namespace alma::sim {
namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
constexpr double kG = 9.81;

Mat3 Skew(const Vec3& v) {
  Mat3 S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

Mat3 Rpy(double r, double p, double y) {
  return (Eigen::AngleAxisd(y, Vec3::UnitZ()) * Eigen::AngleAxisd(p, Vec3::UnitY()) *
          Eigen::AngleAxisd(r, Vec3::UnitX()))
      .toRotationMatrix();
}

std::string Inertial(double m, const Vec3& xyz, const Vec3& rpy, const Mat3& I) {
  std::ostringstream s;
  s.precision(17);
  s << "<inertial><origin xyz='" << xyz.x() << " " << xyz.y() << " " << xyz.z() << "' rpy='" << rpy.x() << " "
    << rpy.y() << " " << rpy.z() << "'/><mass value='" << m << "'/><inertia ixx='" << I(0, 0) << "' ixy='"
    << I(0, 1) << "' ixz='" << I(0, 2) << "' iyy='" << I(1, 1) << "' iyz='" << I(1, 2) << "' izz='" << I(2, 2)
    << "'/></inertial>";
  return s.str();
}

std::string Origin(const Vec3& xyz, const Vec3& rpy) {
  std::ostringstream s;
  s.precision(17);
  s << "<origin xyz='" << xyz.x() << " " << xyz.y() << " " << xyz.z() << "' rpy='" << rpy.x() << " " << rpy.y()
    << " " << rpy.z() << "'/>";
  return s.str();
}

// A full (non-diagonal) inertia tensor, symmetric positive definite.
Mat3 Tensor(double a, double b, double c, double xy, double xz, double yz) {
  Mat3 I;
  I << a, xy, xz, xy, b, yz, xz, yz, c;
  return I;
}

// Single pendulum: revolute joint with a rotated joint frame, CoM off the axis, rotated inertial frame.
struct Pendulum {
  double m = 1.7;
  Vec3 com{0.1, 0.05, -0.6};
  Vec3 inertial_rpy{0.3, -0.2, 0.5};
  Mat3 I = Tensor(0.03, 0.05, 0.02, 0.004, -0.002, 0.003);  // in the inertial frame
  Vec3 joint_xyz{0.0, 0.0, 1.5};
  Vec3 joint_rpy{0.2, 0.1, -0.3};
  Vec3 axis_local{0.0, 1.0, 0.0};
  std::string Urdf() const {
    return "<robot name='pendulum'><link name='world_link'>" +
           Inertial(1.0, Vec3::Zero(), Vec3::Zero(), Mat3::Identity()) +
           "</link><link name='bob'>" + Inertial(m, com, inertial_rpy, I) +
           "<collision><geometry><sphere radius='0.05'/></geometry></collision></link>"
           "<joint name='hinge' type='continuous'><parent link='world_link'/><child link='bob'/>" +
           Origin(joint_xyz, joint_rpy) + "<axis xyz='0 1 0'/></joint>"
           "<link name='tip'/><joint name='tip_fixed' type='fixed'><parent link='bob'/><child link='tip'/>" +
           Origin(Vec3(0.0, 0.0, -0.7), Vec3(0.0, 0.4, 0.0)) + "</joint></robot>";
  }
};

TEST(BulletRobot, DoublePrecisionCheckPasses) { EXPECT_NO_THROW(CheckBulletDoublePrecision()); }

TEST(BulletRobot, SinglePendulumMassAndBiasAnalytic) {
  Pendulum p;
  BulletRobotOptions opt;
  opt.floating_base = false;
  auto robot = BulletRobot::FromUrdfString(p.Urdf(), opt);
  ASSERT_EQ(robot->nq(), 1);
  ASSERT_EQ(robot->nv(), 1);
  ASSERT_EQ(robot->JointNames().at(0), "hinge");
  const Mat3 R_J = Rpy(p.joint_rpy.x(), p.joint_rpy.y(), p.joint_rpy.z());
  const Vec3 a = R_J * p.axis_local;  // axis in I (constant)
  const Mat3 I_link = Rpy(p.inertial_rpy.x(), p.inertial_rpy.y(), p.inertial_rpy.z()) * p.I *
                      Rpy(p.inertial_rpy.x(), p.inertial_rpy.y(), p.inertial_rpy.z()).transpose();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int k = 0; k < 20; ++k) {
    const double th = u(rng), thd = u(rng);
    const Mat3 R = R_J * Eigen::AngleAxisd(th, p.axis_local).toRotationMatrix();  // R_I,bob
    const Vec3 c = R * p.com;                                                       // axis point -> CoM
    const double M_ref = a.dot(R * I_link * R.transpose() * a) + p.m * a.cross(c).squaredNorm();
    const double b_ref = p.m * kG * Vec3::UnitZ().dot(a.cross(c));  // dV/dtheta, V = m g z_com
    Eigen::VectorXd q(1), v(1);
    q << th;
    v << thd;
    const Eigen::MatrixXd M = robot->MassMatrix(q);
    const Eigen::VectorXd b = robot->NonlinearEffects(q, v);
    EXPECT_NEAR(M(0, 0), M_ref, 1e-12 * M_ref);
    EXPECT_NEAR(b[0], b_ref, 1e-10 * (std::abs(b_ref) + 1.0));
    // Frame poses: bob origin on the joint, tip via the fixed joint.
    robot->SetState(q, v);
    const Eigen::Isometry3d T_bob = robot->FramePose("bob");
    EXPECT_TRUE(T_bob.translation().isApprox(p.joint_xyz, 1e-12));
    EXPECT_TRUE(T_bob.linear().isApprox(R, 1e-12));
    const Eigen::Isometry3d T_tip = robot->FramePose("tip");
    EXPECT_TRUE(T_tip.translation().isApprox(p.joint_xyz + R * Vec3(0, 0, -0.7), 1e-12));
    EXPECT_TRUE(T_tip.linear().isApprox(R * Rpy(0.0, 0.4, 0.0), 1e-12));
  }
}

struct DoublePendulum {
  double m1 = 1.3, m2 = 0.8, l1 = 0.7, lc1 = 0.35, lc2 = 0.3, I1 = 0.05, I2 = 0.02;
  std::string Urdf() const {
    std::ostringstream s;
    s.precision(17);
    // Inertias about y are I1, I2; the other axes are irrelevant for planar motion about y.
    s << "<robot name='dp'><link name='base'/>"
      << "<link name='l1'>" << Inertial(m1, Vec3(0, 0, -lc1), Vec3::Zero(), Tensor(0.07, I1, 0.01, 0, 0, 0))
      << "</link><joint name='j1' type='revolute'><parent link='base'/><child link='l1'/>"
      << "<axis xyz='0 1 0'/><limit lower='-10' upper='10' effort='100' velocity='10'/></joint>"
      << "<link name='l2'>" << Inertial(m2, Vec3(0, 0, -lc2), Vec3::Zero(), Tensor(0.03, I2, 0.005, 0, 0, 0))
      << "</link><joint name='j2' type='revolute'><parent link='l1'/><child link='l2'/>"
      << Origin(Vec3(0, 0, -l1), Vec3::Zero())
      << "<axis xyz='0 1 0'/><limit lower='-10' upper='10' effort='100' velocity='10'/></joint></robot>";
    return s.str();
  }
};

TEST(BulletRobot, DoublePendulumMassAndBiasAnalytic) {
  DoublePendulum d;
  BulletRobotOptions opt;
  opt.floating_base = false;
  auto robot = BulletRobot::FromUrdfString(d.Urdf(), opt);
  ASSERT_EQ(robot->nv(), 2);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-2.5, 2.5);
  for (int k = 0; k < 20; ++k) {
    Eigen::VectorXd q(2), v(2);
    q << u(rng), u(rng);
    v << u(rng), u(rng);
    const double c2 = std::cos(q[1]), s2 = std::sin(q[1]);
    Eigen::Matrix2d M_ref;
    M_ref(0, 0) = d.I1 + d.I2 + d.m1 * d.lc1 * d.lc1 + d.m2 * (d.l1 * d.l1 + d.lc2 * d.lc2 + 2 * d.l1 * d.lc2 * c2);
    M_ref(0, 1) = M_ref(1, 0) = d.I2 + d.m2 * (d.lc2 * d.lc2 + d.l1 * d.lc2 * c2);
    M_ref(1, 1) = d.I2 + d.m2 * d.lc2 * d.lc2;
    const double h = d.m2 * d.l1 * d.lc2 * s2;
    Eigen::Vector2d b_ref;
    b_ref[0] = -h * (2 * v[0] * v[1] + v[1] * v[1]) + (d.m1 * d.lc1 + d.m2 * d.l1) * kG * std::sin(q[0]) +
               d.m2 * d.lc2 * kG * std::sin(q[0] + q[1]);
    b_ref[1] = h * v[0] * v[0] + d.m2 * d.lc2 * kG * std::sin(q[0] + q[1]);
    const Eigen::MatrixXd M = robot->MassMatrix(q);
    const Eigen::VectorXd b = robot->NonlinearEffects(q, v);
    EXPECT_LT((M - M_ref).norm(), 1e-12 * M_ref.norm()) << M << "\n" << M_ref;
    EXPECT_LT((b - b_ref).norm(), 1e-10 * (b_ref.norm() + 1.0)) << b.transpose() << " vs " << b_ref.transpose();
  }
}

// A free body: CoM offset from the root-link origin and a rotated, non-diagonal inertia.
TEST(BulletRobot, FloatingBodyNewtonEuler) {
  const double m = 3.2;
  const Vec3 c_B(0.12, -0.07, 0.05);
  const Vec3 rpy(0.4, -0.3, 1.1);
  const Mat3 I_in = Tensor(0.11, 0.07, 0.09, 0.01, -0.02, 0.015);
  const std::string urdf = "<robot name='body'><link name='trunk'>" + Inertial(m, c_B, rpy, I_in) + "</link></robot>";
  auto robot = BulletRobot::FromUrdfString(urdf);
  ASSERT_EQ(robot->nq(), 7);
  ASSERT_EQ(robot->nv(), 6);
  const Mat3 I_B = Rpy(rpy.x(), rpy.y(), rpy.z()) * I_in * Rpy(rpy.x(), rpy.y(), rpy.z()).transpose();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int k = 0; k < 50; ++k) {
    Eigen::VectorXd q(7), v(6), tau(6), vdot(6);
    const Eigen::Quaterniond quat = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
    q << u(rng), u(rng), u(rng), quat.x(), quat.y(), quat.z(), quat.w();
    for (int i = 0; i < 6; ++i) v[i] = u(rng), tau[i] = 5.0 * u(rng);
    const Mat3 R = quat.toRotationMatrix();
    const Vec3 c = R * c_B, omega = v.segment<3>(3);
    const Mat3 I_w = R * I_B * R.transpose();
    const Vec3 f = tau.head<3>(), mo = tau.segment<3>(3);
    // Newton-Euler at the CoM; the wrench given at the base origin moves to the CoM as (f, m - c x f).
    const Vec3 a_com = f / m + Vec3(0, 0, -kG);
    const Vec3 omegadot = I_w.ldlt().solve(mo - c.cross(f) - omega.cross(I_w * omega));
    const Vec3 a_B = a_com - omegadot.cross(c) - omega.cross(omega.cross(c));
    robot->ForwardDynamics(q, v, tau, vdot);
    EXPECT_LT((vdot.head<3>() - a_B).norm(), 1e-10 * (a_B.norm() + 1.0)) << k;
    EXPECT_LT((vdot.segment<3>(3) - omegadot).norm(), 1e-10 * (omegadot.norm() + 1.0)) << k;
    // Analytic mass matrix for v = [v_B, omega] and bias.
    Eigen::Matrix<double, 6, 6> M_ref;
    M_ref << m * Mat3::Identity(), -m * Skew(c), m * Skew(c), I_w - m * Skew(c) * Skew(c);
    const Eigen::MatrixXd M = robot->MassMatrix(q);
    EXPECT_LT((M - M_ref).norm(), 1e-11 * M_ref.norm()) << M << "\n\n" << M_ref;
    const Eigen::VectorXd b = robot->NonlinearEffects(q, v);
    Eigen::VectorXd tau_check = M_ref * vdot + b;
    EXPECT_LT((tau_check - tau).norm(), 1e-9 * (tau.norm() + 1.0));
    // State round trip and frame pose of the root link.
    Eigen::VectorXd q2(7), v2(6);
    robot->SetState(q, v);
    robot->GetState(q2, v2);
    EXPECT_LT((q2.head<3>() - q.head<3>()).norm(), 1e-12);
    EXPECT_NEAR(std::abs(Eigen::Quaterniond(q2[6], q2[3], q2[4], q2[5]).dot(quat)), 1.0, 1e-12);
    EXPECT_LT((v2 - v).norm(), 1e-12);
    EXPECT_TRUE(robot->FramePose("trunk").translation().isApprox(q.head<3>(), 1e-12));
    EXPECT_TRUE(robot->FramePose("trunk").linear().isApprox(R, 1e-12));
    EXPECT_TRUE(robot->CenterOfMass().isApprox(q.head<3>() + c, 1e-12));
  }
}

// A branched floating robot with fixed links, a prismatic joint and rotated inertias.
std::string BranchedUrdf() {
  std::ostringstream s;
  s << "<robot name='branched'><link name='trunk'>"
    << Inertial(8.0, Vec3(0.03, -0.01, 0.02), Vec3(0.1, 0.2, 0.3), Tensor(0.3, 0.5, 0.6, 0.02, 0.01, -0.03))
    << "</link>";
  const char* legs[] = {"LF", "RF", "LH"};
  const double sx[] = {1, 1, -1}, sy[] = {1, -1, 1};
  for (int l = 0; l < 3; ++l) {
    const std::string n = legs[l];
    s << "<link name='" << n << "_hip'>"
      << Inertial(1.1, Vec3(0.02, 0.03, 0.0), Vec3(0.2, 0.0, 0.4), Tensor(0.004, 0.005, 0.003, 0.0005, 0, 0.0002))
      << "</link><joint name='" << n << "_HAA' type='revolute'><parent link='trunk'/><child link='" << n
      << "_hip'/>" << Origin(Vec3(0.3 * sx[l], 0.1 * sy[l], 0.0), Vec3(0.0, 0.0, 0.1 * l))
      << "<axis xyz='1 0 0'/><limit lower='-1' upper='1' effort='80' velocity='7.5'/></joint>"
      << "<link name='" << n << "_thigh'>"
      << Inertial(1.5, Vec3(0.0, 0.02, -0.15), Vec3(-0.3, 0.1, 0.2), Tensor(0.02, 0.018, 0.004, 0.001, 0.002, 0))
      << "</link><joint name='" << n << "_HFE' type='revolute'><parent link='" << n << "_hip'/><child link='" << n
      << "_thigh'/>" << Origin(Vec3(0.05, 0.08 * sy[l], 0.0), Vec3(0.1, 0.0, 0.0))
      << "<axis xyz='0 1 0'/><limit lower='-3' upper='3' effort='80' velocity='7.5'/></joint>"
      << "<link name='" << n << "_shank'>"
      << Inertial(0.4, Vec3(0.0, 0.0, -0.17), Vec3(0.0, 0.5, 0.0), Tensor(0.006, 0.006, 0.0008, 0, 0.0003, 0))
      << "</link><joint name='" << n << "_KFE' type='revolute'><parent link='" << n << "_thigh'/><child link='"
      << n << "_shank'/>" << Origin(Vec3(0.0, 0.0, -0.3), Vec3::Zero())
      << "<axis xyz='0 1 0'/><limit lower='-3' upper='3' effort='80' velocity='7.5'/></joint>"
      << "<link name='" << n << "_FOOT'/><joint name='" << n << "_foot_fixed' type='fixed'><parent link='" << n
      << "_shank'/><child link='" << n << "_FOOT'/>" << Origin(Vec3(0.0, 0.0, -0.35), Vec3::Zero()) << "</joint>";
  }
  // A fixed link with mass (merged-in payload) and a prismatic joint on it.
  s << "<link name='payload'>" << Inertial(0.9, Vec3(0.0, 0.01, 0.03), Vec3(0.5, 0, 0), Tensor(0.002, 0.003, 0.004, 0, 0, 0))
    << "</link><joint name='payload_fixed' type='fixed'><parent link='trunk'/><child link='payload'/>"
    << Origin(Vec3(-0.2, 0.0, 0.1), Vec3(0.0, 0.0, 0.7)) << "</joint>"
    << "<link name='slider'>" << Inertial(0.6, Vec3(0.01, 0.0, 0.02), Vec3(0.1, 0.2, 0.0), Tensor(0.001, 0.002, 0.0015, 0.0001, 0, 0))
    << "</link><joint name='SLIDE' type='prismatic'><parent link='payload'/><child link='slider'/>"
    << Origin(Vec3(0.0, 0.05, 0.05), Vec3(0.3, 0.0, 0.0))
    << "<axis xyz='0.6 0 0.8'/><limit lower='-0.2' upper='0.2' effort='100' velocity='1'/></joint></robot>";
  return s.str();
}

TEST(BulletRobot, BranchedRobotConsistency) {
  auto robot = BulletRobot::FromUrdfString(BranchedUrdf());
  ASSERT_EQ(robot->nj(), 10);
  // Caller joint order: reversed Bullet order.
  std::vector<std::string> names(robot->BulletJointNames().rbegin(), robot->BulletJointNames().rend());
  robot->SetJointOrder(names);
  EXPECT_EQ(robot->JointNames(), names);
  const int nv = robot->nv();
  const double mass = robot->TotalMass();
  EXPECT_NEAR(mass, 8.0 + 3 * (1.1 + 1.5 + 0.4) + 0.9 + 0.6, 1e-12);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 30; ++k) {
    Eigen::VectorXd q(robot->nq()), v(nv), tau(nv), vdot(nv);
    const Eigen::Quaterniond quat = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng) + 2.0).normalized();
    q.head<3>() << u(rng), u(rng), u(rng) + 0.5;
    q.segment<4>(3) << quat.x(), quat.y(), quat.z(), quat.w();
    for (int j = 0; j < robot->nj(); ++j) q[7 + j] = 0.15 * u(rng) + (names[j] == "SLIDE" ? 0.0 : u(rng));
    for (int i = 0; i < nv; ++i) v[i] = 2.0 * u(rng), tau[i] = 10.0 * u(rng);
    const Eigen::MatrixXd M = robot->MassMatrix(q);
    const Eigen::VectorXd b = robot->NonlinearEffects(q, v);
    robot->ForwardDynamics(q, v, tau, vdot);
    // M vdot + b = tau (FD consistency), M symmetric positive definite.
    EXPECT_LT((M * vdot + b - tau).norm(), 1e-9 * (tau.norm() + 1.0)) << k;
    EXPECT_LT((M - M.transpose()).norm(), 1e-12 * M.norm());
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues().minCoeff(), 0.0);
    // Linearity in tau.
    Eigen::VectorXd vdot2(nv), vdot0(nv);
    robot->ForwardDynamics(q, v, 2.0 * tau, vdot2);
    robot->ForwardDynamics(q, v, Eigen::VectorXd::Zero(nv), vdot0);
    EXPECT_LT((vdot2 - 2.0 * vdot + vdot0).norm(), 1e-9 * (vdot.norm() + 1.0));
    // Base block of M: linear momentum m (v_B + omega x c), c = base origin -> whole-body CoM.
    robot->SetState(q, v);
    const Vec3 c = robot->CenterOfMass() - q.head<3>();
    EXPECT_TRUE((M.topLeftCorner<3, 3>().isApprox(mass * Mat3::Identity(), 1e-12)));
    EXPECT_LT((M.block<3, 3>(0, 3) + mass * Skew(c)).norm(), 1e-11);
    // Gravity: b(q, 0) base part = [m g e_z, c x m g e_z].
    const Eigen::VectorXd g = robot->NonlinearEffects(q, Eigen::VectorXd::Zero(nv));
    EXPECT_LT((g.head<3>() - Vec3(0, 0, mass * kG)).norm(), 1e-10);
    EXPECT_LT((g.segment<3>(3) - c.cross(Vec3(0, 0, mass * kG))).norm(), 1e-10);
    // Frame poses: a foot frame moves with its shank's joint; check by composing URDF transforms of one leg.
    Eigen::Isometry3d T = robot->FramePose("trunk");
    EXPECT_TRUE(T.translation().isApprox(q.head<3>(), 1e-12));
    EXPECT_TRUE((T.linear().isApprox(quat.toRotationMatrix(), 1e-12)));
    auto joint_q = [&](const std::string& n) {
      for (int j = 0; j < robot->nj(); ++j) {
        if (names[j] == n) return q[7 + j];
      }
      return 0.0;
    };
    auto Tf = [](const Vec3& xyz, const Mat3& R) {
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.linear() = R;
      X.translation() = xyz;
      return X;
    };
    T = T * Tf(Vec3(0.3, 0.1, 0.0), Rpy(0, 0, 0)) * Tf(Vec3::Zero(), Eigen::AngleAxisd(joint_q("LF_HAA"), Vec3::UnitX()).toRotationMatrix());
    T = T * Tf(Vec3(0.05, 0.08, 0.0), Rpy(0.1, 0, 0)) * Tf(Vec3::Zero(), Eigen::AngleAxisd(joint_q("LF_HFE"), Vec3::UnitY()).toRotationMatrix());
    T = T * Tf(Vec3(0.0, 0.0, -0.3), Mat3::Identity()) * Tf(Vec3::Zero(), Eigen::AngleAxisd(joint_q("LF_KFE"), Vec3::UnitY()).toRotationMatrix());
    T = T * Tf(Vec3(0.0, 0.0, -0.35), Mat3::Identity());
    EXPECT_TRUE(robot->FramePose("LF_FOOT").isApprox(T, 1e-12));
    // Prismatic slider: translation along its axis in the joint frame.
    Eigen::Isometry3d Ts = robot->FramePose("trunk") * Tf(Vec3(-0.2, 0, 0.1), Rpy(0, 0, 0.7)) *
                           Tf(Vec3(0.0, 0.05, 0.05), Rpy(0.3, 0, 0)) * Tf(joint_q("SLIDE") * Vec3(0.6, 0, 0.8), Mat3::Identity());
    EXPECT_TRUE(robot->FramePose("slider").isApprox(Ts, 1e-12));
  }
}

// Fixed links merged into their parent body or kept as Bullet fixed links: same dynamics and frames.
TEST(BulletRobot, MergedAndFixedLinksAgree) {
  BulletRobotOptions keep;
  keep.merge_fixed_links = false;
  auto merged = BulletRobot::FromUrdfString(BranchedUrdf());
  auto fixed = BulletRobot::FromUrdfString(BranchedUrdf(), keep);
  EXPECT_LT(merged->MultiBody().getNumLinks(), fixed->MultiBody().getNumLinks());
  ASSERT_EQ(merged->BulletJointNames(), fixed->BulletJointNames());
  EXPECT_NEAR(merged->TotalMass(), fixed->TotalMass(), 1e-12);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 10; ++k) {
    Eigen::VectorXd q(merged->nq()), v(merged->nv());
    const Eigen::Quaterniond quat = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng) + 2.0).normalized();
    q.head<3>() << u(rng), u(rng), u(rng);
    q.segment<4>(3) << quat.x(), quat.y(), quat.z(), quat.w();
    for (int j = 0; j < merged->nj(); ++j) q[7 + j] = 0.15 * u(rng);
    for (int i = 0; i < merged->nv(); ++i) v[i] = u(rng);
    const Eigen::MatrixXd Ma = merged->MassMatrix(q), Mb = fixed->MassMatrix(q);
    EXPECT_LT((Ma - Mb).norm(), 1e-10 * Ma.norm());
    const Eigen::VectorXd ba = merged->NonlinearEffects(q, v), bb = fixed->NonlinearEffects(q, v);
    EXPECT_LT((ba - bb).norm(), 1e-9 * (ba.norm() + 1.0));
    for (const auto& name : merged->LinkNames()) {
      EXPECT_TRUE(merged->FramePose(name).isApprox(fixed->FramePose(name), 1e-12)) << name;
    }
    EXPECT_TRUE(merged->CenterOfMass().isApprox(fixed->CenterOfMass(), 1e-12));
  }
}

TEST(BulletRobot, BadInputIsAClearError) {
  EXPECT_THROW(BulletRobot::FromUrdfString("<robot name='x'><link name='a'/><broken"), std::runtime_error);
  try {
    BulletRobot::FromUrdfFile("/nonexistent/robot.urdf");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.urdf"), std::string::npos);
  }
  // Floating base without mass on the root.
  EXPECT_THROW(BulletRobot::FromUrdfString("<robot name='x'><link name='a'/></robot>"), std::runtime_error);
  auto robot = BulletRobot::FromUrdfString(BranchedUrdf());
  EXPECT_THROW(robot->SetJointOrder({"LF_HAA"}), std::runtime_error);
  std::vector<std::string> bad = robot->BulletJointNames();
  bad[0] = "NOPE";
  EXPECT_THROW(robot->SetJointOrder(bad), std::runtime_error);
  EXPECT_THROW(robot->FramePose("nope"), std::runtime_error);
}

}  // namespace
}  // namespace alma::sim
