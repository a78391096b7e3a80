// URDF -> btMultiBody and the conversions between Bullet's CoM/principal-axis body frames and docs/notation.md.
#include "alma/sim/bullet_robot.hpp"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/Cholesky>

#include <algorithm>
#include <cassert>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

namespace alma::sim {
namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

btVector3 ToBt(const Vec3& v) { return btVector3(v.x(), v.y(), v.z()); }
Vec3 ToEigen(const btVector3& v) { return Vec3(v.x(), v.y(), v.z()); }
btQuaternion ToBt(const Eigen::Quaterniond& q) { return btQuaternion(q.x(), q.y(), q.z(), q.w()); }
Eigen::Quaterniond ToEigen(const btQuaternion& q) { return Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()); }
btTransform ToBt(const Eigen::Isometry3d& T) {
  return btTransform(ToBt(Eigen::Quaterniond(T.linear()).normalized()), ToBt(Vec3(T.translation())));
}
Eigen::Isometry3d ToEigen(const btTransform& T) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = ToEigen(T.getRotation()).normalized().toRotationMatrix();
  out.translation() = ToEigen(T.getOrigin());
  return out;
}
Eigen::Isometry3d ToEigen(const urdf::Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized()
                   .toRotationMatrix();
  T.translation() = Vec3(p.position.x, p.position.y, p.position.z);
  return T;
}

// Mass properties of one URDF link expressed in a reference frame R: mass, CoM, inertia about the CoM (in R).
struct MassProps {
  double mass = 0.0;
  Vec3 com = Vec3::Zero();
  Mat3 inertia = Mat3::Zero();
};

MassProps LinkMass(const urdf::Link& link, const Eigen::Isometry3d& T_RL, const std::string& source) {
  MassProps m;
  if (!link.inertial) return m;
  const urdf::Inertial& in = *link.inertial;
  if (!(in.mass >= 0.0)) {
    throw std::runtime_error(source + ": link '" + link.name + "': <inertial><mass> must be >= 0, got " +
                             std::to_string(in.mass));
  }
  Mat3 I;
  I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;  // in the (rotated) inertial frame
  if (Eigen::SelfAdjointEigenSolver<Mat3>(I).eigenvalues().minCoeff() < -1e-12 * std::max(1.0, I.norm())) {
    throw std::runtime_error(source + ": link '" + link.name + "': <inertial><inertia> is not positive semi-definite");
  }
  const Eigen::Isometry3d T_RI = T_RL * ToEigen(in.origin);
  m.mass = in.mass;
  m.com = T_RI.translation();
  m.inertia = T_RI.linear() * I * T_RI.linear().transpose();
  return m;
}

// A Bullet body: one moving URDF link plus every link welded to it by fixed joints (merged). Its frame K sits at
// the composite CoM with principal axes; T_LK places K in the URDF frame L of the body's first link.
struct Body {
  int first_link = 0;       // index (DFS order) of the URDF link that starts the body
  int parent_body = -1;
  double mass = 0.0;
  Vec3 principal = Vec3::Zero();
  Eigen::Isometry3d T_LK = Eigen::Isometry3d::Identity();
  Vec3 first_moment = Vec3::Zero();
  Mat3 inertia_origin = Mat3::Zero();  // sum of I_k + m_k [c_k]x^T [c_k]x about L's origin, in L
};

// Diagonalises the composite inertia: I_com = V diag(lambda) V^T; Bullet wants principal moments, so K = rotated by V.
void FinishBody(Body& b) {
  if (b.mass <= 0.0) return;
  const Vec3 c = b.first_moment / b.mass;
  const Mat3 Cx = (Mat3() << 0, -c.z(), c.y(), c.z(), 0, -c.x(), -c.y(), c.x(), 0).finished();
  const Mat3 I_com = b.inertia_origin - b.mass * Cx.transpose() * Cx;
  Eigen::SelfAdjointEigenSolver<Mat3> eig(0.5 * (I_com + I_com.transpose()));
  Mat3 V = eig.eigenvectors();
  if (V.determinant() < 0.0) V.col(2) = -V.col(2);
  b.principal = eig.eigenvalues().cwiseMax(0.0);
  b.T_LK.linear() = V;
  b.T_LK.translation() = c;
}

}  // namespace

struct BulletRobot::Scratch {
  btAlignedObjectArray<btScalar> r;
  btAlignedObjectArray<btVector3> v;
  btAlignedObjectArray<btMatrix3x3> m;
  btAlignedObjectArray<btQuaternion> world_to_local;
  btAlignedObjectArray<btVector3> local_origin;
  Eigen::VectorXd q0, v0, tau, col;
};

std::unique_ptr<BulletRobot> BulletRobot::FromUrdfFile(const std::string& path, const BulletRobotOptions& options) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("URDF file '" + path + "' cannot be opened");
  std::stringstream ss;
  ss << in.rdbuf();
  return FromUrdfString(ss.str(), options, path);
}

std::unique_ptr<BulletRobot> BulletRobot::FromUrdfString(const std::string& xml, const BulletRobotOptions& options,
                                                         const std::string& source) {
  CheckBulletDoublePrecision();
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  if (!model) throw std::runtime_error(source + ": not a valid URDF (urdfdom parse error, see the log above)");
  urdf::LinkConstSharedPtr root = model->getRoot();
  if (!root) throw std::runtime_error(source + ": URDF has no root link");

  std::unique_ptr<BulletRobot> r(new BulletRobot());
  r->name_ = model->getName();
  r->root_link_ = root->name;
  r->floating_ = options.floating_base;
  r->gravity_z_ = options.gravity_z;
  r->scratch_ = std::make_unique<Scratch>();

  // Depth-first order: a parent always precedes its children, as Bullet requires.
  std::vector<urdf::LinkConstSharedPtr> order;
  std::vector<int> parent_of;  // index into order (-1 for the root)
  {
    std::vector<std::pair<urdf::LinkConstSharedPtr, int>> stack{{root, -1}};
    while (!stack.empty()) {
      auto [link, parent] = stack.back();
      stack.pop_back();
      const int me = static_cast<int>(order.size());
      order.push_back(link);
      parent_of.push_back(parent);
      for (auto it = link->child_links.rbegin(); it != link->child_links.rend(); ++it) stack.push_back({*it, me});
    }
  }
  // Bodies: a new one for the root and for every moving joint; fixed-joint children merge into their parent's
  // body (option merge_fixed_links) or get a Bullet fixed link of their own.
  const int n_urdf = static_cast<int>(order.size());
  std::vector<int> body_of(n_urdf, 0);
  std::vector<Eigen::Isometry3d> T_body_urdf(n_urdf, Eigen::Isometry3d::Identity());  // T_{L_first, L_k}
  std::vector<Body> bodies;
  for (int k = 0; k < n_urdf; ++k) {
    const urdf::Link& link = *order[k];
    const bool merge = k > 0 && options.merge_fixed_links && link.parent_joint->type == urdf::Joint::FIXED;
    if (k == 0 || !merge) {
      Body b;
      b.first_link = k;
      b.parent_body = k == 0 ? -1 : body_of[parent_of[k]];
      bodies.push_back(b);
      body_of[k] = static_cast<int>(bodies.size()) - 1;
    } else {
      body_of[k] = body_of[parent_of[k]];
      T_body_urdf[k] = T_body_urdf[parent_of[k]] * ToEigen(link.parent_joint->parent_to_joint_origin_transform);
    }
    Body& b = bodies[body_of[k]];
    const MassProps m = LinkMass(link, T_body_urdf[k], source);
    const Mat3 Cx = (Mat3() << 0, -m.com.z(), m.com.y(), m.com.z(), 0, -m.com.x(), -m.com.y(), m.com.x(), 0).finished();
    b.mass += m.mass;
    b.first_moment += m.mass * m.com;
    b.inertia_origin += m.inertia + m.mass * Cx.transpose() * Cx;
  }
  for (auto& b : bodies) FinishBody(b);
  const int n_links = static_cast<int>(bodies.size()) - 1;
  if (r->floating_ && bodies[0].mass <= 0.0) {
    throw std::runtime_error(source + ": root link '" + root->name +
                             "' has no mass; a floating base needs an <inertial> on the root link");
  }

  r->mb_ = new btMultiBody(n_links, bodies[0].mass, ToBt(bodies[0].principal), !r->floating_, false);
  btMultiBody& mb = *r->mb_;
  r->T_base_body_ = bodies[0].T_LK;
  for (const auto& b : bodies) {
    r->body_mass_.push_back(b.mass);
    r->total_mass_ += b.mass;
  }
  for (int k = 0; k < n_urdf; ++k) {
    r->link_names_.push_back(order[k]->name);
    r->frames_.push_back({body_of[k] - 1, bodies[body_of[k]].T_LK.inverse() * T_body_urdf[k]});
  }

  for (int bi = 1; bi <= n_links; ++bi) {
    const Body& bc = bodies[bi];
    const Body& bp = bodies[bc.parent_body];
    const urdf::Link& link = *order[bc.first_link];
    const urdf::Joint& joint = *link.parent_joint;
    const int i = bi - 1;                 // Bullet link index
    const int parent = bc.parent_body - 1;  // Bullet index of the parent (-1 = base)
    // Joint frame J in the parent body's first-link frame; J = child frame L at q = 0.
    const Eigen::Isometry3d T_PJ =
        T_body_urdf[parent_of[bc.first_link]] * ToEigen(joint.parent_to_joint_origin_transform);
    // Child body frame K, parent body frame Kp.
    const Mat3 R_KKp = bc.T_LK.linear().transpose() * T_PJ.linear().transpose() * bp.T_LK.linear();
    const btQuaternion rot_parent_to_this = ToBt(Eigen::Quaterniond(R_KKp).normalized());
    const Vec3 parent_com_to_pivot = bp.T_LK.linear().transpose() * (T_PJ.translation() - bp.T_LK.translation());
    const Vec3 pivot_to_com = bc.T_LK.linear().transpose() * bc.T_LK.translation();
    Vec3 axis_J(joint.axis.x, joint.axis.y, joint.axis.z);
    const std::string where = source + ": joint '" + joint.name + "'";
    JointInfo info;
    info.name = joint.name;
    info.child_link = link.name;
    switch (joint.type) {
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS:
      case urdf::Joint::PRISMATIC: {
        if (axis_J.norm() < 1e-12) throw std::runtime_error(where + ": <axis> must be non-zero");
        axis_J.normalize();
        const Vec3 axis_K = bc.T_LK.linear().transpose() * axis_J;
        if (joint.type == urdf::Joint::PRISMATIC) {
          mb.setupPrismatic(i, bc.mass, ToBt(bc.principal), parent, rot_parent_to_this, ToBt(axis_K),
                            ToBt(parent_com_to_pivot), ToBt(pivot_to_com), true);
          info.type = JointInfo::Type::kPrismatic;
        } else {
          mb.setupRevolute(i, bc.mass, ToBt(bc.principal), parent, rot_parent_to_this, ToBt(axis_K),
                           ToBt(parent_com_to_pivot), ToBt(pivot_to_com), true);
          info.type = joint.type == urdf::Joint::CONTINUOUS ? JointInfo::Type::kContinuous
                                                           : JointInfo::Type::kRevolute;
        }
        if (joint.limits) {
          info.has_limits = joint.type != urdf::Joint::CONTINUOUS && joint.limits->upper > joint.limits->lower;
          info.lower = joint.limits->lower;
          info.upper = joint.limits->upper;
          info.effort = joint.limits->effort;
          info.velocity = joint.limits->velocity;
        }
        if (joint.dynamics) {
          info.damping = joint.dynamics->damping;
          info.friction = joint.dynamics->friction;
        }
        if (info.damping < 0.0 || info.friction < 0.0 || info.effort < 0.0 || info.velocity < 0.0) {
          throw std::runtime_error(where + ": damping, friction, effort and velocity must be >= 0");
        }
        r->joints_.push_back(info);
        r->joints_bullet_link_.push_back(i);
        r->bullet_joint_names_.push_back(joint.name);
        break;
      }
      case urdf::Joint::FIXED:
        mb.setupFixed(i, bc.mass, ToBt(bc.principal), parent, rot_parent_to_this, ToBt(parent_com_to_pivot),
                      ToBt(pivot_to_com));
        break;
      default:
        throw std::runtime_error(where + ": type not supported (revolute, continuous, prismatic, fixed only)");
    }
  }
  mb.finalizeMultiDof();
  // Torque control: no Bullet damping (joint damping/friction are modelled by the world), gyroscopic terms on.
  mb.setLinearDamping(0.0);
  mb.setAngularDamping(0.0);
  mb.setUseGyroTerm(true);
  mb.setMaxCoordinateVelocity(1e3);
  mb.setCanSleep(false);
  mb.setHasSelfCollision(false);
  r->order_.resize(r->joints_.size());
  for (size_t j = 0; j < r->order_.size(); ++j) r->order_[j] = static_cast<int>(j);
  r->order_names_ = r->bullet_joint_names_;

  mb.setBaseWorldTransform(ToBt(options.base_pose * r->T_base_body_));  // fixed base: forever; floating: initial

  std::vector<std::vector<std::pair<Eigen::Isometry3d, btCollisionShape*>>> parts(bodies.size());
  if (options.collision_shapes) {
    for (int k = 0; k < n_urdf; ++k) {
      const urdf::Link& link = *order[k];
      const Body& b = bodies[body_of[k]];
      for (const auto& c : link.collision_array) {
        if (!c || !c->geometry) continue;
        const Eigen::Isometry3d T_KG = b.T_LK.inverse() * T_body_urdf[k] * ToEigen(c->origin);
        btCollisionShape* shape = nullptr;
        switch (c->geometry->type) {
          case urdf::Geometry::BOX: {
            const auto& bx = static_cast<const urdf::Box&>(*c->geometry);
            shape = new btBoxShape(btVector3(bx.dim.x / 2, bx.dim.y / 2, bx.dim.z / 2));
            break;
          }
          case urdf::Geometry::SPHERE:
            shape = new btSphereShape(static_cast<const urdf::Sphere&>(*c->geometry).radius);
            break;
          case urdf::Geometry::CYLINDER: {
            const auto& cy = static_cast<const urdf::Cylinder&>(*c->geometry);
            shape = new btCylinderShapeZ(btVector3(cy.radius, cy.radius, cy.length / 2));
            break;
          }
          default:
            std::cerr << "alma sim: " << source << ": link '" << link.name
                      << "': collision mesh skipped (only box, cylinder and sphere are simulated)\n";
        }
        if (shape) {
          r->shapes_.push_back(shape);
          parts[body_of[k]].push_back({T_KG, shape});
        }
      }
    }
  }
  {
    for (size_t bi = 0; bi < bodies.size(); ++bi) {
      if (parts[bi].empty()) {
        // A body without shapes still needs a collider: Bullet assigns multibody constraints (joint limits,
        // friction motors) to islands through the links' colliders. This one collides with nothing.
        auto* shape = new btSphereShape(0.001);
        r->shapes_.push_back(shape);
        auto* col = new btMultiBodyLinkCollider(&mb, static_cast<int>(bi) - 1);
        col->setCollisionShape(shape);
        r->placeholders_.push_back(col);
        r->colliders_.push_back(col);
        if (bi == 0) {
          mb.setBaseCollider(col);
        } else {
          mb.getLink(static_cast<int>(bi) - 1).m_collider = col;
        }
        continue;
      }
      btCollisionShape* shape = parts[bi][0].second;
      if (parts[bi].size() > 1 || !parts[bi][0].first.isApprox(Eigen::Isometry3d::Identity(), 1e-12)) {
        auto* compound = new btCompoundShape(false, static_cast<int>(parts[bi].size()));
        for (const auto& [T, sh] : parts[bi]) compound->addChildShape(ToBt(T), sh);
        r->shapes_.push_back(compound);
        shape = compound;
      }
      const int link_index = static_cast<int>(bi) - 1;
      auto* col = new btMultiBodyLinkCollider(&mb, link_index);
      col->setCollisionShape(shape);
      col->setFriction(1.0);
      r->colliders_.push_back(col);
      if (link_index < 0) {
        mb.setBaseCollider(col);
      } else {
        mb.getLink(link_index).m_collider = col;
      }
    }
  }
  r->UpdateKinematics();
  return r;
}

BulletRobot::~BulletRobot() {
  for (auto* c : colliders_) delete c;
  for (auto it = shapes_.rbegin(); it != shapes_.rend(); ++it) delete *it;
  delete mb_;
}

void BulletRobot::SetJointOrder(const std::vector<std::string>& names) {
  if (names.size() != bullet_joint_names_.size()) {
    throw std::runtime_error("BulletRobot::SetJointOrder: expected " + std::to_string(bullet_joint_names_.size()) +
                             " joint names, got " + std::to_string(names.size()));
  }
  std::map<std::string, int> index;
  for (size_t i = 0; i < bullet_joint_names_.size(); ++i) index[bullet_joint_names_[i]] = static_cast<int>(i);
  std::vector<int> order;
  std::vector<bool> seen(names.size(), false);
  for (const auto& n : names) {
    auto it = index.find(n);
    if (it == index.end()) throw std::runtime_error("BulletRobot::SetJointOrder: unknown joint '" + n + "'");
    if (seen[it->second]) throw std::runtime_error("BulletRobot::SetJointOrder: joint '" + n + "' given twice");
    seen[it->second] = true;
    order.push_back(it->second);
  }
  order_ = order;
  order_names_ = names;
}

bool BulletRobot::HasLink(const std::string& name) const {
  for (const auto& n : link_names_) {
    if (n == name) return true;
  }
  return false;
}

int BulletRobot::BulletLinkIndex(const std::string& link) const {
  for (size_t i = 0; i < link_names_.size(); ++i) {
    if (link_names_[i] == link) return frames_[i].bullet_link;
  }
  throw std::runtime_error("BulletRobot '" + name_ + "': unknown link '" + link + "'");
}

Eigen::VectorXd BulletRobot::Neutral() const {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(nq());
  if (floating_) q[6] = 1.0;
  return q;
}

void BulletRobot::UpdateKinematics() {
  mb_->forwardKinematics(scratch_->world_to_local, scratch_->local_origin);
  mb_->updateCollisionObjectWorldTransforms(scratch_->world_to_local, scratch_->local_origin);
}

void BulletRobot::SetState(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v) {
  assert(q.size() == nq() && v.size() == nv());
  int o = 0;
  if (floating_) {
    Eigen::Isometry3d T_IB = Eigen::Isometry3d::Identity();
    T_IB.translation() = q.head<3>();
    T_IB.linear() = Eigen::Quaterniond(q[6], q[3], q[4], q[5]).normalized().toRotationMatrix();
    mb_->setBaseWorldTransform(ToBt(T_IB * T_base_body_));
    const Vec3 omega = v.segment<3>(3);
    const Vec3 r_com = T_IB.linear() * T_base_body_.translation();
    mb_->setBaseOmega(ToBt(omega));
    mb_->setBaseVel(ToBt(Vec3(v.head<3>() + omega.cross(r_com))));
    o = 7;
  }
  const int ov = floating_ ? 6 : 0;
  for (int j = 0; j < nj(); ++j) {
    const int link = joints_bullet_link_[order_[j]];
    mb_->setJointPos(link, q[o + j]);
    mb_->setJointVel(link, v[ov + j]);
  }
  UpdateKinematics();
}

void BulletRobot::GetState(Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v) const {
  assert(q.size() == nq() && v.size() == nv());
  int o = 0, ov = 0;
  if (floating_) {
    const Eigen::Isometry3d T_IB = ToEigen(mb_->getBaseWorldTransform()) * T_base_body_.inverse();
    const Eigen::Quaterniond quat(T_IB.linear());
    q.head<3>() = T_IB.translation();
    q[3] = quat.x();
    q[4] = quat.y();
    q[5] = quat.z();
    q[6] = quat.w();
    const Vec3 omega = ToEigen(mb_->getBaseOmega());
    const Vec3 r_com = T_IB.linear() * T_base_body_.translation();
    v.head<3>() = ToEigen(mb_->getBaseVel()) - omega.cross(r_com);
    v.segment<3>(3) = omega;
    o = 7;
    ov = 6;
  }
  for (int j = 0; j < nj(); ++j) {
    const int link = joints_bullet_link_[order_[j]];
    q[o + j] = mb_->getJointPos(link);
    v[ov + j] = mb_->getJointVel(link);
  }
}

void BulletRobot::GetJointState(Eigen::Ref<Eigen::VectorXd> q_j, Eigen::Ref<Eigen::VectorXd> qd_j) const {
  for (int j = 0; j < nj(); ++j) {
    const int link = joints_bullet_link_[order_[j]];
    q_j[j] = mb_->getJointPos(link);
    qd_j[j] = mb_->getJointVel(link);
  }
}

void BulletRobot::ClearForces() { mb_->clearForcesAndTorques(); }

void BulletRobot::ApplyExternalForce(int bullet_link, const Eigen::Vector3d& force_I, const Eigen::Vector3d& point_I) {
  if (bullet_link < 0) {
    const Vec3 com = ToEigen(mb_->getBasePos());
    mb_->addBaseForce(ToBt(force_I));
    mb_->addBaseTorque(ToBt(Vec3((point_I - com).cross(force_I))));
  } else {
    const Vec3 com = ToEigen(mb_->getLink(bullet_link).m_cachedWorldTransform.getOrigin());
    mb_->addLinkForce(bullet_link, ToBt(force_I));
    mb_->addLinkTorque(bullet_link, ToBt(Vec3((point_I - com).cross(force_I))));
  }
}

void BulletRobot::ApplyGeneralizedForce(const Eigen::Ref<const Eigen::VectorXd>& tau) {
  int o = 0;
  if (floating_) {
    // Power balance v_B.f + omega.m = v_com.f + omega.(m - r x f): the CoM sees f and m - r x f, r = r_B->com.
    const Eigen::Isometry3d T_IB = ToEigen(mb_->getBaseWorldTransform()) * T_base_body_.inverse();
    const Vec3 r_com = T_IB.linear() * T_base_body_.translation();
    const Vec3 f = tau.head<3>();
    mb_->addBaseForce(ToBt(f));
    mb_->addBaseTorque(ToBt(Vec3(tau.segment<3>(3) - r_com.cross(f))));
    o = 6;
  }
  for (int j = 0; j < nj(); ++j) mb_->addJointTorque(joints_bullet_link_[order_[j]], tau[o + j]);
}

void BulletRobot::RunAba(Eigen::Ref<Eigen::VectorXd> vdot, bool gravity) {
  if (gravity) {
    const btVector3 g(0.0, 0.0, gravity_z_);
    if (floating_) mb_->addBaseForce(g * body_mass_[0]);
    for (int i = 0; i < mb_->getNumLinks(); ++i) mb_->addLinkForce(i, g * body_mass_[i + 1]);
  }
  Scratch& s = *scratch_;
  // dt = 0: accelerations only, velocities untouched. Output layout (Bullet): [omegadot_I (3), a_com_I (3),
  // qdd per dof], stored at scratch_r[dofCount].
  mb_->computeAccelerationsArticulatedBodyAlgorithmMultiDof(0.0, s.r, s.v, s.m, false, false, false);
  const btScalar* out = &s.r[mb_->getNumDofs()];
  int ov = 0;
  if (floating_) {
    const Vec3 omegadot(out[0], out[1], out[2]);
    const Vec3 a_com(out[3], out[4], out[5]);
    const Vec3 omega = ToEigen(mb_->getBaseOmega());
    const Eigen::Isometry3d T_IB = ToEigen(mb_->getBaseWorldTransform()) * T_base_body_.inverse();
    const Vec3 r_com = T_IB.linear() * T_base_body_.translation();
    // a_com = a_B + omegadot x r + omega x (omega x r)
    vdot.head<3>() = a_com - omegadot.cross(r_com) - omega.cross(omega.cross(r_com));
    vdot.segment<3>(3) = omegadot;
    ov = 6;
  }
  for (int j = 0; j < nj(); ++j) {
    vdot[ov + j] = out[6 + mb_->getLink(joints_bullet_link_[order_[j]]).m_dofOffset];
  }
  mb_->clearForcesAndTorques();
}

void BulletRobot::ForwardDynamics(const Eigen::Ref<const Eigen::VectorXd>& q,
                                  const Eigen::Ref<const Eigen::VectorXd>& v,
                                  const Eigen::Ref<const Eigen::VectorXd>& tau, Eigen::Ref<Eigen::VectorXd> vdot) {
  assert(tau.size() == nv() && vdot.size() == nv());
  SetState(q, v);
  mb_->clearForcesAndTorques();
  ApplyGeneralizedForce(tau);
  RunAba(vdot, true);
}

Eigen::MatrixXd BulletRobot::MassMatrix(const Eigen::Ref<const Eigen::VectorXd>& q) {
  const int n = nv();
  SetState(q, Eigen::VectorXd::Zero(n));
  Eigen::MatrixXd Minv(n, n);
  Eigen::VectorXd e = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd col(n);
  for (int k = 0; k < n; ++k) {
    e.setZero();
    e[k] = 1.0;
    mb_->clearForcesAndTorques();
    ApplyGeneralizedForce(e);
    RunAba(col, false);  // v = 0, no gravity: vdot = M^-1 e_k
    Minv.col(k) = col;
  }
  Minv = 0.5 * (Minv + Minv.transpose());
  Eigen::MatrixXd M = Minv.ldlt().solve(Eigen::MatrixXd::Identity(n, n));
  return 0.5 * (M + M.transpose());
}

Eigen::VectorXd BulletRobot::NonlinearEffects(const Eigen::Ref<const Eigen::VectorXd>& q,
                                              const Eigen::Ref<const Eigen::VectorXd>& v) {
  const Eigen::MatrixXd M = MassMatrix(q);
  Eigen::VectorXd a0(nv());
  ForwardDynamics(q, v, Eigen::VectorXd::Zero(nv()), a0);
  return -M * a0;  // M a0 + b = 0
}

Eigen::Isometry3d BulletRobot::FramePose(const std::string& link) const {
  for (size_t i = 0; i < link_names_.size(); ++i) {
    if (link_names_[i] != link) continue;
    const Frame& f = frames_[i];
    const btTransform T_IK =
        f.bullet_link < 0 ? mb_->getBaseWorldTransform() : mb_->getLink(f.bullet_link).m_cachedWorldTransform;
    return ToEigen(T_IK) * f.T_body_link;
  }
  throw std::runtime_error("BulletRobot '" + name_ + "': unknown link '" + link + "'");
}

Eigen::Vector3d BulletRobot::CenterOfMass() const {
  Vec3 c = body_mass_[0] * ToEigen(mb_->getBasePos());
  for (int i = 0; i < mb_->getNumLinks(); ++i) {
    c += body_mass_[i + 1] * ToEigen(mb_->getLink(i).m_cachedWorldTransform.getOrigin());
  }
  return c / total_mass_;
}

double BulletRobot::LowestColliderZ() const {
  double z = std::numeric_limits<double>::infinity();
  for (const auto* c : colliders_) {
    if (std::find(placeholders_.begin(), placeholders_.end(), c) != placeholders_.end()) continue;
    btVector3 lo, hi;
    c->getCollisionShape()->getAabb(c->getWorldTransform(), lo, hi);
    z = std::min(z, static_cast<double>(lo.z()));
  }
  return z;
}

void BulletRobot::AddToWorld(btMultiBodyDynamicsWorld& world, int collision_group, int collision_mask) {
  world.addMultiBody(mb_);
  for (auto* c : colliders_) {
    const bool placeholder = std::find(placeholders_.begin(), placeholders_.end(), c) != placeholders_.end();
    world.addCollisionObject(c, placeholder ? 0 : collision_group, placeholder ? 0 : collision_mask);
  }
}

void BulletRobot::RemoveFromWorld(btMultiBodyDynamicsWorld& world) {
  for (auto* c : colliders_) world.removeCollisionObject(c);
  world.removeMultiBody(mb_);
}

}  // namespace alma::sim
