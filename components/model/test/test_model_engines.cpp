// Our dynamics against engines nobody here wrote: Bullet's Featherstone btMultiBody (through the simulator's
// alma::sim::BulletRobot) and DART (libdart-dev, test-only). DART's skeleton is built here straight from urdfdom
// with one DART body per URDF link (WeldJoint for fixed joints), so it shares no tree code with alma_model.
#include <gtest/gtest.h>

#include <dart/dynamics/BodyNode.hpp>
#include <dart/dynamics/FreeJoint.hpp>
#include <dart/dynamics/PrismaticJoint.hpp>
#include <dart/dynamics/RevoluteJoint.hpp>
#include <dart/dynamics/Skeleton.hpp>
#include <dart/dynamics/WeldJoint.hpp>
#include <urdf_parser/urdf_parser.h>

#include <fstream>
#include <sstream>

#include "alma/model/centroidal_kinematics.hpp"
#include "bullet_check.hpp"
#include "test_util.hpp"

namespace alma::model::test {
namespace {

using dart::dynamics::BodyNode;
using dart::dynamics::SkeletonPtr;

Eigen::Isometry3d ToIso(const urdf::Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return T;
}

dart::dynamics::Inertia ToDartInertia(const urdf::Link& link) {
  if (!link.inertial) return dart::dynamics::Inertia(0.0, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Zero());
  const auto& in = *link.inertial;
  Eigen::Matrix3d I;
  I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  const Eigen::Isometry3d T = ToIso(in.origin);
  return dart::dynamics::Inertia(in.mass, T.translation(), T.linear() * I * T.linear().transpose());
}

void AddChildren(const urdf::ModelInterface& u, const urdf::Link& link, BodyNode* parent, const SkeletonPtr& skel) {
  for (const auto& joint : link.child_joints) {
    const auto child = u.getLink(joint->child_link_name);
    BodyNode::Properties body;
    body.mName = child->name;
    body.mInertia = ToDartInertia(*child);
    const Eigen::Isometry3d T = ToIso(joint->parent_to_joint_origin_transform);
    const Eigen::Vector3d axis(joint->axis.x, joint->axis.y, joint->axis.z);
    BodyNode* node = nullptr;
    if (joint->type == urdf::Joint::FIXED) {
      dart::dynamics::WeldJoint::Properties jp;
      jp.mName = joint->name;
      jp.mT_ParentBodyToJoint = T;
      node = skel->createJointAndBodyNodePair<dart::dynamics::WeldJoint>(parent, jp, body).second;
    } else if (joint->type == urdf::Joint::PRISMATIC) {
      dart::dynamics::PrismaticJoint::Properties jp;
      jp.mName = joint->name;
      jp.mT_ParentBodyToJoint = T;
      jp.mAxis = axis.normalized();
      node = skel->createJointAndBodyNodePair<dart::dynamics::PrismaticJoint>(parent, jp, body).second;
    } else {
      dart::dynamics::RevoluteJoint::Properties jp;
      jp.mName = joint->name;
      jp.mT_ParentBodyToJoint = T;
      jp.mAxis = axis.normalized();
      node = skel->createJointAndBodyNodePair<dart::dynamics::RevoluteJoint>(parent, jp, body).second;
    }
    AddChildren(u, *child, node, skel);
  }
}

SkeletonPtr BuildDart(const std::string& path, bool floating) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  const auto u = urdf::parseURDF(ss.str());
  EXPECT_TRUE(u != nullptr);
  auto skel = dart::dynamics::Skeleton::create(u->getName());
  BodyNode::Properties body;
  body.mName = u->getRoot()->name;
  body.mInertia = ToDartInertia(*u->getRoot());
  BodyNode* root = nullptr;
  if (floating) {
    dart::dynamics::FreeJoint::Properties jp;
    jp.mName = "root_free_joint";
    root = skel->createJointAndBodyNodePair<dart::dynamics::FreeJoint>(nullptr, jp, body).second;
  } else {
    dart::dynamics::WeldJoint::Properties jp;
    jp.mName = "root_weld_joint";
    root = skel->createJointAndBodyNodePair<dart::dynamics::WeldJoint>(nullptr, jp, body).second;
  }
  AddChildren(*u, *u->getRoot(), root, skel);
  skel->setGravity(Eigen::Vector3d(0.0, 0.0, -9.81));
  return skel;
}

/// Our v -> DART's generalized velocity: v_d = T v (FreeJoint velocities are the body twist in body axes,
/// angular first; joints permuted by name).
Eigen::MatrixXd VelocityMap(const Model& m, const dart::dynamics::Skeleton& skel, const Eigen::Matrix3d& R) {
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(m.nv(), m.nv());
  if (m.floating_base()) {
    T.block<3, 3>(0, 3) = R.transpose();
    T.block<3, 3>(3, 0) = R.transpose();
  }
  for (int j = 0; j < m.nj(); ++j) {
    const auto* joint = skel.getJoint(m.joint_names()[j]);
    T(static_cast<int>(joint->getIndexInSkeleton(0)), m.nv_base() + j) = 1.0;
  }
  return T;
}

void SetDartState(const Model& m, dart::dynamics::Skeleton& skel, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                  const Eigen::MatrixXd& T) {
  Eigen::VectorXd qd(m.nv());
  qd.setZero();
  if (m.floating_base()) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = q.head<3>();
    X.linear() = Eigen::Quaterniond(q[6], q[3], q[4], q[5]).normalized().toRotationMatrix();
    qd.head<6>() = dart::dynamics::FreeJoint::convertToPositions(X);
  }
  for (int j = 0; j < m.nj(); ++j) {
    qd[skel.getJoint(m.joint_names()[j])->getIndexInSkeleton(0)] = q[m.nq() - m.nj() + j];
  }
  skel.setPositions(qd);
  skel.setVelocities(T * v);
}

struct EngineCase {
  std::string name, path;
  bool floating;
  ModelOptions options;
};

std::vector<EngineCase> EngineCases() {
  std::vector<EngineCase> cases = {
      {"alma_c", AlmaCUrdf(), true, ModelOptions::AlmaC()},
      {"serial_arm_fixed", Fixture("serial_arm.urdf"), false, ModelOptions{false, {}}},
      {"serial_arm_floating", Fixture("serial_arm.urdf"), true, ModelOptions{true, {}}},
      {"double_pendulum", Fixture("double_pendulum.urdf"), false, ModelOptions{false, {}}},
  };
  if (HaveAnymal()) cases.push_back({"anymal_c", AnymalUrdf(), true, ModelOptions{}});
  return cases;
}

class Engines : public ::testing::TestWithParam<EngineCase> {};

TEST_P(Engines, MassMatrixNonlinearEffectsFramesAndMomentumMatchDart) {
  const EngineCase& c = GetParam();
  const Model m = Model::FromUrdfFile(c.path, c.options);
  const SkeletonPtr skel = BuildDart(c.path, c.floating);
  ASSERT_EQ(static_cast<int>(skel->getNumDofs()), m.nv());
  Data<double> d(m);
  std::mt19937 rng(21);
  double worst_M = 0, worst_b = 0, worst_p = 0, worst_h = 0, worst_c = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = RandomConfiguration(m, rng);
    const Eigen::VectorXd v = RandomVelocity(m, rng, 2.0);
    ForwardKinematics(m, d, q);
    const Eigen::MatrixXd T = VelocityMap(m, *skel, d.base_rotation);
    SetDartState(m, *skel, q, v, T);
    const Eigen::MatrixXd Md = skel->getMassMatrix();
    // b_ours = T^T (c_dart + M_dart Tdot v), Tdot v = [0; -R^T (omega x v_B)] for the free joint.
    Eigen::VectorXd Tdv = Eigen::VectorXd::Zero(m.nv());
    if (m.floating_base()) Tdv.segment<3>(3) = -d.base_rotation.transpose() * v.segment<3>(3).cross(v.head<3>());
    const Eigen::VectorXd b_dart = T.transpose() * (skel->getCoriolisAndGravityForces() + Md * Tdv);
    worst_M = std::max(worst_M, RelError(Crba(m, d, q), T.transpose() * Md * T));
    worst_b = std::max(worst_b, RelError(NonlinearEffects(m, d, q, v), b_dart));
    CentroidalMomentumMatrix(m, d, q);
    for (size_t f = 0; f < m.frames().size(); ++f) {
      const auto* body = skel->getBodyNode(m.frames()[f].name);
      ASSERT_NE(body, nullptr) << m.frames()[f].name;
      const Eigen::Isometry3d X = body->getWorldTransform();
      worst_p = std::max(worst_p, (X.translation() - d.frame_position[f]).cwiseAbs().maxCoeff());
      worst_p = std::max(worst_p, (X.linear() - d.frame_rotation[f]).cwiseAbs().maxCoeff());
    }
    // Centroidal momentum as the sum of DART's link momenta about DART's CoM.
    const Eigen::Vector3d com = skel->getCOM();
    worst_c = std::max(worst_c, (com - d.com).cwiseAbs().maxCoeff());
    Eigen::Matrix<double, 6, 1> h = Eigen::Matrix<double, 6, 1>::Zero();
    for (size_t i = 0; i < skel->getNumBodyNodes(); ++i) {
      const auto* body = skel->getBodyNode(i);
      const double mass = body->getMass();
      const Eigen::Vector3d p = mass * body->getCOMLinearVelocity();
      const Eigen::Matrix3d R = body->getWorldTransform().linear();
      h.head<3>() += p;
      h.tail<3>() += (body->getCOM() - com).cross(p) +
                     R * body->getInertia().getMoment() * R.transpose() * body->getAngularVelocity();
    }
    worst_h = std::max(worst_h, RelError(d.Ag * v, h));
  }
  EXPECT_LT(worst_M, 1e-10) << c.name;
  EXPECT_LT(worst_b, 1e-10) << c.name;
  EXPECT_LT(worst_p, 1e-12) << c.name;
  EXPECT_LT(worst_c, 1e-12) << c.name;
  EXPECT_LT(worst_h, 1e-10) << c.name;
  std::cout << c.name << " vs DART: M " << worst_M << ", b " << worst_b << ", frames " << worst_p << ", com "
            << worst_c << ", h " << worst_h << "\n";
}

TEST_P(Engines, DynamicsMatchBullet) {
  const EngineCase& c = GetParam();
  BulletCheckOptions o;
  o.samples = 100;
  o.floating_base = c.floating;
  o.tolerance = 1e-6;
  const BulletCheckResult r = CheckAgainstBullet(c.path, o);
  EXPECT_TRUE(r.passed);
  EXPECT_EQ(r.samples, 100);
  EXPECT_LT(r.mass_matrix, 1e-6) << c.name;
  EXPECT_LT(r.nonlinear_effects, 1e-6) << c.name;
  EXPECT_LT(r.forward_dynamics, 1e-6) << c.name;
  EXPECT_LT(r.frame_position, 1e-9) << c.name << " " << r.worst_frame;
  EXPECT_LT(r.frame_rotation, 1e-9) << c.name;
  EXPECT_LT(r.center_of_mass, 1e-9) << c.name;
  EXPECT_LT(r.cmm, 1e-6) << c.name;
  std::cout << c.name << " vs Bullet: M " << r.mass_matrix << ", b " << r.nonlinear_effects << ", FD "
            << r.forward_dynamics << ", frames " << r.frame_position << "/" << r.frame_rotation << ", com "
            << r.center_of_mass << ", cmm " << r.cmm << "\n";
}

INSTANTIATE_TEST_SUITE_P(Models, Engines, ::testing::ValuesIn(EngineCases()),
                         [](const ::testing::TestParamInfo<EngineCase>& info) { return info.param.name; });

// The checker must be able to fail: a model whose inertia differs from the URDF Bullet reads is caught.
TEST(BulletCheck, DetectsADifferentModel) {
  std::ifstream f(Fixture("serial_arm.urdf"));
  std::stringstream ss;
  ss << f.rdbuf();
  std::string xml = ss.str();
  const std::string from = "<mass value=\"1.2\"/>", to = "<mass value=\"1.3\"/>";
  xml.replace(xml.find(from), from.size(), to);
  const Model changed = Model::FromUrdfString(xml, ModelOptions{false, {}});
  const Model original = Model::FromUrdfFile(Fixture("serial_arm.urdf"), ModelOptions{false, {}});
  Data<double> dc(changed), d0(original);
  std::mt19937 rng(5);
  const Eigen::VectorXd q = RandomConfiguration(original, rng);
  EXPECT_GT(RelError(Crba(changed, dc, q), Crba(original, d0, q)), 1e-3);
}

}  // namespace
}  // namespace alma::model::test
