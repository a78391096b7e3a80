// The Bullet world: robot, ground, doors, balls, boxes, sensors, fixed step.
#include "alma/sim/world.hpp"

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletCollision/CollisionShapes/btStaticPlaneShape.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyPoint2Point.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <LinearMath/btAabbUtil2.h>
#include <LinearMath/btDefaultMotionState.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace alma::sim {
namespace {

btVector3 Bt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
Eigen::Vector3d Eig(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
btTransform Bt(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  return btTransform(btQuaternion(q.x(), q.y(), q.z(), q.w()), Bt(Eigen::Vector3d(T.translation())));
}

// ALMA C joint order of docs/notation.md (used as the default vector order when the URDF has these joints).
const std::vector<std::string> kAlmaJointOrder = {
    "LF_HAA", "LF_HFE", "LF_KFE", "RF_HAA", "RF_HFE", "RF_KFE", "LH_HAA", "LH_HFE", "LH_KFE",
    "RH_HAA", "RH_HFE", "RH_KFE", "ARM_SH_ROT", "ARM_SH_FLE", "ARM_EL_FLE", "ARM_EL_ROT", "ARM_WR_FLE", "ARM_WR_ROT"};

constexpr int kMaxPendingForces = 64;
constexpr int kRobotGroup = 1;         // collision group of the robot's colliders (AddToWorld)
constexpr double kGraspClearance = 0.01;  // [m] a released ball collides with the robot again once this far clear

// Bullet 3.24 predicts multibody link transforms every step for continuous collision detection and deformables;
// this world uses neither, so the prediction pass (a second forward-kinematics sweep) is skipped.
class MultiBodyWorld : public btMultiBodyDynamicsWorld {
 public:
  using btMultiBodyDynamicsWorld::btMultiBodyDynamicsWorld;

 protected:
  void predictUnconstraintMotion(btScalar dt) override { btDiscreteDynamicsWorld::predictUnconstraintMotion(dt); }
};

}  // namespace

struct World::Impl {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  std::unique_ptr<btBoxShape> ground_shape;
  std::unique_ptr<btCollisionObject> ground;
  std::vector<std::unique_ptr<btMultiBodyConstraint>> constraints;
  // Joint limit constraints are in the solver only near their limit (each row costs an articulated-body solve).
  struct Limit {
    btMultiBody* mb;
    int link;
    double lower, upper;
    btMultiBodyConstraint* c;
    bool active;
  };
  std::vector<Limit> limits;
  struct Pending {
    int robot_link = -2;  // -2: object force
    int object = -1;
    Eigen::Vector3d f, p;
  };
  std::vector<Pending> pending;
  btAlignedObjectArray<btQuaternion> world_to_local;
  btAlignedObjectArray<btVector3> local_origin;
};

struct World::SceneObject {
  ObjectTruth::Kind kind;
  std::string name;
  int spec = 0;  // index into the config's doors/balls/boxes
  // door
  std::unique_ptr<btMultiBody> door;
  std::unique_ptr<btMultiBodyLinkCollider> door_collider;
  double k = 0, d = 0, rest = 0;
  // ball / box
  std::unique_ptr<btRigidBody> body;
  std::unique_ptr<btCollisionShape> shape;
  // grasp (balls with attached_to): held by a point-to-point constraint until released
  std::unique_ptr<btMultiBodyPoint2Point> grasp;
  std::string grasp_frame;
  bool held = false;
  bool clearing = false;  // released, robot collisions still off until the ball is clear of the robot
};

World::World(const WorldConfig& config) : config_(config), impl_(std::make_unique<Impl>()), rng_(config.seed) {
  CheckBulletDoublePrecision();
  dt_ns_ = static_cast<std::int64_t>(std::llround(config_.dt * 1e9));
  Impl& w = *impl_;
  w.world = std::make_unique<MultiBodyWorld>(&w.dispatcher, &w.broadphase, &w.solver, &w.config);
  dyn_ = w.world.get();
  dyn_->setGravity(btVector3(0, 0, config_.gravity));
  dyn_->getSolverInfo().m_numIterations = config_.solver_iterations;
  w.pending.reserve(kMaxPendingForces);

  if (config_.ground) {
    // Ground: the top face (z = 0) of a 200 m x 200 m x 1 m static box. Unlike an infinite plane its bounding box
    // ends at z = 0, so the broadphase only pairs it with bodies near the ground (a plane pairs with every link).
    w.ground_shape = std::make_unique<btBoxShape>(btVector3(100.0, 100.0, 0.5));
    w.ground = std::make_unique<btCollisionObject>();
    w.ground->setCollisionShape(w.ground_shape.get());
    w.ground->setWorldTransform(btTransform(btQuaternion::getIdentity(), btVector3(0, 0, -0.5)));
    w.ground->setFriction(config_.ground_friction);
    w.ground->setRestitution(config_.ground_restitution);
    dyn_->addCollisionObject(w.ground.get(), 2, -1);
  }

  // Robot.
  BulletRobotOptions opt;
  opt.floating_base = config_.floating_base;
  opt.base_pose = config_.base_pose;
  opt.collision_shapes = config_.robot_collisions;
  opt.gravity_z = config_.gravity;
  robot_ = BulletRobot::FromUrdfFile(config_.urdf, opt);
  if (!config_.joint_order.empty()) {
    try {
      robot_->SetJointOrder(config_.joint_order);
    } catch (const std::exception& e) {
      throw std::runtime_error(config_.source + ": key 'robot.joint_order': " + e.what());
    }
  } else {
    std::vector<std::string> names = robot_->BulletJointNames();
    if (std::is_permutation(names.begin(), names.end(), kAlmaJointOrder.begin(), kAlmaJointOrder.end())) {
      robot_->SetJointOrder(kAlmaJointOrder);
    }
  }
  const int n = robot_->nj();
  Eigen::VectorXd q = robot_->Neutral(), v = Eigen::VectorXd::Zero(robot_->nv());
  const int o = robot_->FloatingBase() ? 7 : 0;
  for (const auto& [name, value] : config_.initial_joints) {
    const auto& names = robot_->JointNames();
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) {
      throw std::runtime_error(config_.source + ": key 'robot.initial_joints." + name + "': no such joint in '" +
                               config_.urdf + "'");
    }
    q[o + static_cast<int>(it - names.begin())] = value;
  }
  if (robot_->FloatingBase()) {
    q.head<3>() = config_.base_pose.translation();
    const Eigen::Quaterniond quat(config_.base_pose.linear());
    q.segment<4>(3) << quat.x(), quat.y(), quat.z(), quat.w();
  }
  robot_->SetState(q, v);
  if (config_.place_on_ground && robot_->FloatingBase()) {
    const double lowest = robot_->LowestColliderZ();
    if (std::isfinite(lowest)) q[2] -= lowest;
    robot_->SetState(q, v);
  }
  for (auto* c : robot_->Colliders()) {
    c->setFriction(config_.robot_friction);
    // Friction anchors keep a sticking contact's point and correct its tangential drift (m_frictionERP); without
    // them a standing foot creeps a few mm/s under a small constant tangential load (docs/sim.md).
    if (config_.friction_anchors && !getenv("ALMA_NO_ANCHORS")) c->setCollisionFlags(c->getCollisionFlags() | btCollisionObject::CF_HAS_FRICTION_ANCHOR);
  }
  robot_->AddToWorld(*dyn_, 1, -1);
  tau_cmd_ = Eigen::VectorXd::Zero(n);
  tau_applied_ = Eigen::VectorXd::Zero(n);
  damping_.resize(n);
  effort_.resize(n);
  for (int j = 0; j < n; ++j) {
    const JointInfo& ji = robot_->Joint(j);
    damping_[j] = ji.damping * config_.joint_damping_scale;
    effort_[j] = ji.effort > 0.0 ? ji.effort : std::numeric_limits<double>::infinity();
    const int link = robot_->JointBulletLink(j);
    if (config_.joint_limits && ji.has_limits) {
      w.constraints.push_back(
          std::make_unique<btMultiBodyJointLimitConstraint>(&robot_->MultiBody(), link, ji.lower, ji.upper));
      w.limits.push_back({&robot_->MultiBody(), link, ji.lower, ji.upper, w.constraints.back().get(), true});
    }
    const double friction = ji.friction * config_.joint_friction_scale;
    if (friction > 0.0) {  // Coulomb friction as a velocity motor with bounded impulse (stick and slip)
      w.constraints.push_back(
          std::make_unique<btMultiBodyJointMotor>(&robot_->MultiBody(), link, 0.0, friction * config_.dt));
    }
  }

  // Doors: fixed-base multibody, one revolute joint about the hinge's z axis.
  for (size_t i = 0; i < config_.doors.size(); ++i) {
    const DoorSpec& s = config_.doors[i];
    auto obj = std::make_unique<SceneObject>();
    obj->kind = ObjectTruth::Kind::kDoor;
    obj->name = s.name;
    obj->spec = static_cast<int>(i);
    obj->k = s.stiffness;
    obj->d = s.damping;
    obj->rest = s.rest_angle;
    const double m = s.mass, wd = s.width, t = s.thickness, h = s.height;
    const btVector3 inertia(m * (t * t + h * h) / 12.0, m * (wd * wd + h * h) / 12.0, m * (wd * wd + t * t) / 12.0);
    obj->door = std::make_unique<btMultiBody>(1, 0.0, btVector3(0, 0, 0), true, false);
    btMultiBody& mb = *obj->door;
    mb.setupRevolute(0, m, inertia, -1, btQuaternion::getIdentity(), btVector3(0, 0, 1), btVector3(0, 0, h / 2),
                     btVector3(wd / 2, 0, 0), true);
    mb.finalizeMultiDof();
    mb.setLinearDamping(0.0);
    mb.setAngularDamping(0.0);
    mb.setCanSleep(false);
    mb.setBaseWorldTransform(Bt(s.hinge_pose));
    mb.setJointPos(0, s.initial_angle);
    obj->shape = std::make_unique<btBoxShape>(btVector3(wd / 2, t / 2, h / 2));
    obj->door_collider = std::make_unique<btMultiBodyLinkCollider>(&mb, 0);
    obj->door_collider->setCollisionShape(obj->shape.get());
    obj->door_collider->setFriction(s.friction);
    mb.getLink(0).m_collider = obj->door_collider.get();
    btAlignedObjectArray<btQuaternion> wl;
    btAlignedObjectArray<btVector3> lo;
    mb.forwardKinematics(wl, lo);
    mb.updateCollisionObjectWorldTransforms(wl, lo);
    dyn_->addMultiBody(&mb);
    dyn_->addCollisionObject(obj->door_collider.get(), 4, -1 & ~2);  // doors do not collide with the ground
    w.constraints.push_back(std::make_unique<btMultiBodyJointLimitConstraint>(&mb, 0, s.lower, s.upper));
    w.limits.push_back({&mb, 0, s.lower, s.upper, w.constraints.back().get(), true});
    if (s.coulomb > 0.0) {
      w.constraints.push_back(std::make_unique<btMultiBodyJointMotor>(&mb, 0, 0.0, s.coulomb * config_.dt));
    }
    objects_.push_back(std::move(obj));
  }
  auto add_rigid = [&](ObjectTruth::Kind kind, const std::string& name, int spec, btCollisionShape* shape,
                       double mass, const Eigen::Isometry3d& pose, double friction, double restitution) {
    auto obj = std::make_unique<SceneObject>();
    obj->kind = kind;
    obj->name = name;
    obj->spec = spec;
    obj->shape.reset(shape);
    btVector3 inertia(0, 0, 0);
    shape->calculateLocalInertia(mass, inertia);
    btRigidBody::btRigidBodyConstructionInfo info(mass, nullptr, shape, inertia);
    info.m_startWorldTransform = Bt(pose);
    info.m_friction = friction;
    info.m_restitution = restitution;
    info.m_linearDamping = 0.0;
    info.m_angularDamping = 0.0;
    obj->body = std::make_unique<btRigidBody>(info);
    obj->body->setActivationState(DISABLE_DEACTIVATION);
    dyn_->addRigidBody(obj->body.get(), 8, -1);
    objects_.push_back(std::move(obj));
  };
  for (size_t i = 0; i < config_.balls.size(); ++i) {
    const BallSpec& s = config_.balls[i];
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = s.position;
    add_rigid(ObjectTruth::Kind::kBall, s.name, static_cast<int>(i), new btSphereShape(s.radius), s.mass, pose,
              s.friction, s.restitution);
    objects_.back()->body->setLinearVelocity(Bt(s.velocity));
  }
  // Grasps: a ball held at a robot frame. The constraint pins the ball's centre to the frame origin (a point on
  // the frame's Bullet body), so the arm carries the ball's weight and inertia; the ball ignores the robot's
  // colliders while held (it sits inside the gripper) and until it is clear of them after the release.
  for (auto& o : objects_) {
    if (o->kind != ObjectTruth::Kind::kBall) continue;
    const BallSpec& s = config_.balls[o->spec];
    if (s.attached_to.empty()) continue;
    if (!robot_->HasLink(s.attached_to)) {
      throw std::runtime_error(config_.source + ": key '" + s.key + ".attached_to': no link '" + s.attached_to +
                               "' in '" + config_.urdf + "'");
    }
    btMultiBody& rmb = robot_->MultiBody();
    const Eigen::Vector3d p = robot_->FramePose(s.attached_to).translation();
    btTransform T = o->body->getWorldTransform();
    T.setOrigin(Bt(p));
    o->body->setWorldTransform(T);
    o->body->setCenterOfMassTransform(T);
    const int link = robot_->BulletLinkIndex(s.attached_to);
    const btTransform T_link = link < 0 ? rmb.getBaseWorldTransform() : rmb.getLink(link).m_cachedWorldTransform;
    o->grasp = std::make_unique<btMultiBodyPoint2Point>(&rmb, link, o->body.get(), T_link.inverse() * Bt(p),
                                                        btVector3(0, 0, 0));
    o->grasp->finalizeMultiDof();
    dyn_->addMultiBodyConstraint(o->grasp.get());
    o->grasp_frame = s.attached_to;
    o->held = true;
    o->body->getBroadphaseHandle()->m_collisionFilterMask &= ~kRobotGroup;
  }
  for (size_t i = 0; i < config_.boxes.size(); ++i) {
    const BoxSpec& s = config_.boxes[i];
    add_rigid(ObjectTruth::Kind::kBox, s.name, static_cast<int>(i), new btBoxShape(Bt(Eigen::Vector3d(s.size / 2))),
              s.mass, s.pose, s.friction, s.restitution);
  }
  for (auto& c : w.constraints) {
    c->finalizeMultiDof();
    dyn_->addMultiBodyConstraint(c.get());  // all once: the world's array keeps the capacity
  }
  UpdateLimitConstraints();

  // IMU on the root link (its origin and axes).
  if (!config_.imu.link.empty() && config_.imu.link != robot_->RootLink()) {
    throw std::runtime_error(config_.source + ": key 'sensors.imu.link': the IMU must be on the root link '" +
                             robot_->RootLink() + "', got '" + config_.imu.link + "'");
  }
  enc_q_.resize(n);
  enc_qd_.resize(n);
  enc_tau_.resize(n);
  qj_.resize(n);
  qdj_.resize(n);
  UpdateSensors(true);
}

World::~World() {
  Impl& w = *impl_;
  for (auto& l : w.limits) {
    if (!l.active) dyn_->addMultiBodyConstraint(l.c);  // so that every constraint is removed once below
  }
  for (auto& c : w.constraints) dyn_->removeMultiBodyConstraint(c.get());
  for (auto& o : objects_)
    if (o->grasp && o->held) dyn_->removeMultiBodyConstraint(o->grasp.get());
  for (auto& o : objects_) {
    if (o->door) {
      dyn_->removeCollisionObject(o->door_collider.get());
      dyn_->removeMultiBody(o->door.get());
    } else {
      dyn_->removeRigidBody(o->body.get());
    }
  }
  robot_->RemoveFromWorld(*dyn_);
  if (w.ground) dyn_->removeCollisionObject(w.ground.get());
}

void World::SetJointTorques(const Eigen::Ref<const Eigen::VectorXd>& tau) {
  assert(tau.size() == tau_cmd_.size());
  tau_cmd_ = tau;  // same size: no allocation
}

int World::ObjectIndex(const std::string& name) const {
  for (size_t i = 0; i < objects_.size(); ++i) {
    if (objects_[i]->name == name) return static_cast<int>(i);
  }
  return -1;
}

int World::ObjectIndex(const char* name) const {
  if (name == nullptr) return -1;
  for (size_t i = 0; i < objects_.size(); ++i) {
    if (std::strcmp(objects_[i]->name.c_str(), name) == 0) return static_cast<int>(i);
  }
  return -1;
}

const char* ToString(GraspStatus status) {
  switch (status) {
    case GraspStatus::kReleased: return "released";
    case GraspStatus::kAlreadyReleased: return "already released";
    case GraspStatus::kNotGrasped: return "not held (the object has no attached_to)";
    case GraspStatus::kUnknownObject: return "no such object";
  }
  return "unknown status";
}

GraspStatus World::Release(int object) {
  if (object < 0 || object >= NumObjects()) return GraspStatus::kUnknownObject;
  SceneObject& o = *objects_[object];
  if (!o.grasp) return GraspStatus::kNotGrasped;
  if (!o.held) return GraspStatus::kAlreadyReleased;
  dyn_->removeMultiBodyConstraint(o.grasp.get());  // array removal: no allocation
  o.held = false;
  o.clearing = true;
  return GraspStatus::kReleased;
}

bool World::Held(int object) const {
  return object >= 0 && object < NumObjects() && objects_[object]->held;
}

const char* World::GraspFrame(int object) const {
  return object >= 0 && object < NumObjects() && objects_[object]->held ? objects_[object]->grasp_frame.c_str() : "";
}

void World::UpdateGraspClearance() {
  // A released ball starts inside the gripper's colliders: it collides with the robot again only once its bounding
  // box (grown by kGraspClearance) overlaps none of the robot's (else Bullet would push it out of the hand).
  for (auto& o : objects_) {
    if (!o->clearing) continue;
    btVector3 lo, hi;
    o->body->getAabb(lo, hi);
    const btVector3 margin(kGraspClearance, kGraspClearance, kGraspClearance);
    lo -= margin;
    hi += margin;
    bool overlap = false;
    for (const btMultiBodyLinkCollider* c : robot_->Colliders()) {
      btVector3 clo, chi;
      c->getCollisionShape()->getAabb(c->getWorldTransform(), clo, chi);
      overlap = overlap || TestAabbAgainstAabb2(lo, hi, clo, chi);
    }
    if (overlap) continue;
    o->body->getBroadphaseHandle()->m_collisionFilterMask |= kRobotGroup;
    o->clearing = false;
  }
}

bool World::ApplyExternalForce(const std::string& target, const Eigen::Vector3d& f, const Eigen::Vector3d& p) {
  const int obj = ObjectIndex(target);
  if (obj >= 0) {
    ApplyObjectForce(obj, f, p);
    return true;
  }
  if (!robot_->HasLink(target)) return false;
  ApplyRobotForce(robot_->BulletLinkIndex(target), f, p);
  return true;
}

void World::ApplyRobotForce(int bullet_link, const Eigen::Vector3d& f, const Eigen::Vector3d& p) {
  if (static_cast<int>(impl_->pending.size()) < kMaxPendingForces) impl_->pending.push_back({bullet_link, -1, f, p});
}

void World::ApplyObjectForce(int object, const Eigen::Vector3d& f, const Eigen::Vector3d& p) {
  if (object < 0 || object >= NumObjects()) return;
  if (static_cast<int>(impl_->pending.size()) < kMaxPendingForces) impl_->pending.push_back({-2, object, f, p});
}

void World::UpdateLimitConstraints() {
  const double dt = config_.dt;
  for (auto& l : impl_->limits) {
    const double q = l.mb->getJointPos(l.link), qd = l.mb->getJointVel(l.link);
    // Active within 0.02 rad of a limit or when the next few steps at the current speed would reach it.
    const bool near = q - l.lower < 0.02 + std::max(0.0, -qd) * 4.0 * dt || l.upper - q < 0.02 + std::max(0.0, qd) * 4.0 * dt;
    if (near && !l.active) dyn_->addMultiBodyConstraint(l.c);
    if (!near && l.active) dyn_->removeMultiBodyConstraint(l.c);
    l.active = near;
  }
}

void World::SyncKinematics() const {
  if (!kinematics_dirty_) return;
  robot_->UpdateKinematics();
  kinematics_dirty_ = false;
}

void World::Step() {
  btMultiBody& mb = robot_->MultiBody();
  mb.clearForcesAndTorques();
  const int n = nj();
  robot_->GetJointState(qj_, qdj_);
  for (int j = 0; j < n; ++j) {
    const double tau = std::clamp(tau_cmd_[j], -effort_[j], effort_[j]);
    tau_applied_[j] = tau;
    mb.addJointTorque(robot_->JointBulletLink(j), tau - damping_[j] * qdj_[j]);
  }
  for (auto& o : objects_) {
    if (o->door) {
      o->door->clearForcesAndTorques();
      const double th = o->door->getJointPos(0), thd = o->door->getJointVel(0);
      o->door->addJointTorque(0, -o->k * (th - o->rest) - o->d * thd);
    } else {
      o->body->clearForces();
    }
  }
  if (!impl_->pending.empty()) SyncKinematics();
  for (const auto& pf : impl_->pending) {
    if (pf.robot_link >= -1) {
      robot_->ApplyExternalForce(pf.robot_link, pf.f, pf.p);
    } else {
      SceneObject& o = *objects_[pf.object];
      if (o.door) {
        const Eigen::Vector3d com = Eig(o.door->getLink(0).m_cachedWorldTransform.getOrigin());
        o.door->addLinkForce(0, Bt(pf.f));
        o.door->addLinkTorque(0, Bt(Eigen::Vector3d((pf.p - com).cross(pf.f))));
      } else {
        const Eigen::Vector3d com = Eig(o.body->getCenterOfMassPosition());
        o.body->applyForce(Bt(pf.f), Bt(Eigen::Vector3d(pf.p - com)));
      }
    }
  }
  impl_->pending.clear();
  UpdateLimitConstraints();
  dyn_->stepSimulation(config_.dt, 0, config_.dt);
  kinematics_dirty_ = true;  // link frames are recomputed on demand (Robot())
  for (auto& o : objects_) {
    if (o->door) o->door->forwardKinematics(impl_->world_to_local, impl_->local_origin);
  }
  ++steps_;
  UpdateGraspClearance();
  UpdateSensors(false);
  UpdateContactFrames();
}

void World::UpdateSensors(bool first) {
  // Encoders.
  robot_->GetJointState(qj_, qdj_);
  const EncoderSpec& e = config_.encoders;
  for (int j = 0; j < nj(); ++j) {
    enc_q_[j] = qj_[j] + e.q.bias + e.q.stddev * normal_(rng_);
    enc_qd_[j] = qdj_[j] + e.qd.bias + e.qd.stddev * normal_(rng_);
    enc_tau_[j] = tau_applied_[j] + e.tau.bias + e.tau.stddev * normal_(rng_);
  }
  // IMU at the root-link origin: orientation, body-frame angular velocity, proper acceleration R^T (a - g).
  const btMultiBody& mb = robot_->MultiBody();
  const Eigen::Isometry3d T = robot_->FramePose(robot_->RootLink());
  const Eigen::Matrix3d R = T.linear();
  Eigen::Vector3d vel = Eigen::Vector3d::Zero(), omega = Eigen::Vector3d::Zero();
  if (robot_->FloatingBase()) {
    omega = Eig(mb.getBaseOmega());
    vel = Eig(mb.getBaseVel()) - omega.cross(Eigen::Vector3d(Eig(mb.getBasePos()) - T.translation()));
  }
  const Eigen::Vector3d acc = first ? Eigen::Vector3d::Zero() : Eigen::Vector3d((vel - imu_prev_vel_) / config_.dt);
  imu_prev_vel_ = vel;
  const ImuSpec& s = config_.imu;
  auto noisy = [&](const NoiseSpec& n) {
    return Eigen::Vector3d(n.bias + n.stddev * normal_(rng_), n.bias + n.stddev * normal_(rng_),
                           n.bias + n.stddev * normal_(rng_));
  };
  const Eigen::Vector3d dth = noisy(s.orientation);
  Eigen::Quaterniond qo(R);
  if (dth.norm() > 0.0) qo = qo * Eigen::Quaterniond(Eigen::AngleAxisd(dth.norm(), dth.normalized()));
  imu_.orientation = qo.normalized();
  imu_.angular_velocity = R.transpose() * omega + noisy(s.angular_velocity);
  imu_.linear_acceleration = R.transpose() * (acc - Eigen::Vector3d(0, 0, config_.gravity)) + noisy(s.linear_acceleration);
}

int World::ContactPoints(int object) const {
  const auto& o = *objects_[object];
  const btCollisionObject* me = o.door ? static_cast<const btCollisionObject*>(o.door_collider.get()) : o.body.get();
  int points = 0;
  btDispatcher* d = dyn_->getDispatcher();
  for (int i = 0; i < d->getNumManifolds(); ++i) {
    const btPersistentManifold* m = d->getManifoldByIndexInternal(i);
    if (m->getBody0() == me || m->getBody1() == me) points += m->getNumContacts();
  }
  return points;
}

int World::RobotContactPoints() const {
  int points = 0;
  btDispatcher* d = dyn_->getDispatcher();
  for (int i = 0; i < d->getNumManifolds(); ++i) {
    const btPersistentManifold* m = d->getManifoldByIndexInternal(i);
    const auto* a = btMultiBodyLinkCollider::upcast(m->getBody0());
    const auto* b = btMultiBodyLinkCollider::upcast(m->getBody1());
    if ((a && a->m_multiBody == &robot_->MultiBody()) || (b && b->m_multiBody == &robot_->MultiBody())) {
      points += m->getNumContacts();
    }
  }
  return points;
}

int World::AddContactFrame(const std::string& link, double radius) {
  ContactFrame f;
  f.link = link;
  f.bullet_link = robot_->BulletLinkIndex(link);  // throws for an unknown link
  // A frame at the end of its body (ARM_ELBOW at the end of the upper arm) is touched by the next body's collider
  // as well (the forearm's near the elbow joint): contacts within the radius on a child body count too.
  const btMultiBody& mb = robot_->MultiBody();
  for (int i = 0; i < mb.getNumLinks(); ++i)
    if (mb.getParent(i) == f.bullet_link) f.child_links.push_back(i);
  f.radius = radius;
  contact_frames_.push_back(f);
  return static_cast<int>(contact_frames_.size()) - 1;
}

void World::UpdateContactFrames() {
  if (contact_frames_.empty()) return;
  SyncKinematics();
  btMultiBody& mb = robot_->MultiBody();
  btDispatcher* d = dyn_->getDispatcher();
  for (auto& f : contact_frames_) {
    f.in_contact = false;
    f.force.setZero();
    const btCollisionObject* me = f.bullet_link < 0 ? static_cast<const btCollisionObject*>(mb.getBaseCollider())
                                                    : mb.getLink(f.bullet_link).m_collider;
    if (!me) continue;
    auto mine = [&](const btCollisionObject* o) {
      if (o == me) return true;
      for (int c : f.child_links)
        if (o == mb.getLink(c).m_collider) return true;
      return false;
    };
    const Eigen::Vector3d p = robot_->FramePose(f.link).translation();
    for (int i = 0; i < d->getNumManifolds(); ++i) {
      const btPersistentManifold* m = d->getManifoldByIndexInternal(i);
      const bool a = mine(m->getBody0()), b = !a && mine(m->getBody1());
      if (!a && !b) continue;
      if (mine(m->getBody0()) && mine(m->getBody1())) continue;  // the robot's own bodies
      for (int k = 0; k < m->getNumContacts(); ++k) {
        const btManifoldPoint& cp = m->getContactPoint(k);
        if (cp.getDistance() > 0.005) continue;
        const Eigen::Vector3d pt = Eig(a ? cp.m_positionWorldOnA : cp.m_positionWorldOnB);
        if ((pt - p).norm() > f.radius) continue;
        f.in_contact = true;
        // Impulses act on body A along +normal (normalWorldOnB points from B to A) and the friction directions.
        const Eigen::Vector3d J = Eig(cp.m_normalWorldOnB * cp.m_appliedImpulse +
                                      cp.m_lateralFrictionDir1 * cp.m_appliedImpulseLateral1 +
                                      cp.m_lateralFrictionDir2 * cp.m_appliedImpulseLateral2);
        f.force += (a ? 1.0 : -1.0) * J / config_.dt;
      }
    }
  }
}

ObjectTruth World::Object(int i) const {
  const auto& o = *objects_[i];
  ObjectTruth t;
  t.kind = o.kind;
  t.name = o.name.c_str();
  if (o.door) {
    t.nq = t.nv = 1;
    t.q[0] = o.door->getJointPos(0);
    t.v[0] = o.door->getJointVel(0);
  } else {
    t.nq = 7;
    t.nv = 6;
    const btTransform& T = o.body->getWorldTransform();
    const btQuaternion q = T.getRotation();
    const double qa[7] = {T.getOrigin().x(), T.getOrigin().y(), T.getOrigin().z(), q.x(), q.y(), q.z(), q.w()};
    std::copy(qa, qa + 7, t.q);
    const btVector3 lv = o.body->getLinearVelocity(), av = o.body->getAngularVelocity();
    const double va[6] = {lv.x(), lv.y(), lv.z(), av.x(), av.y(), av.z()};
    std::copy(va, va + 6, t.v);
  }
  return t;
}

}  // namespace alma::sim
