#pragma once
// The Bullet world (no DDS): the robot from its URDF, ground, scene objects (doors, balls, boxes), sensors, and a
// 1 kHz fixed step. Keys of the world YAML: docs/sim.md.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "alma/sim/bullet_robot.hpp"

class btMultiBodyDynamicsWorld;

namespace alma::sim {

/// Gaussian noise plus a constant bias for one sensor channel (same value for every axis/joint).
struct NoiseSpec {
  double stddev = 0.0;
  double bias = 0.0;
};

/// A door: a rotational mass-spring-damper about a vertical hinge (the planner's object model, docs/sim.md):
///   I_h theta_dd = -k (theta - theta_0) - d theta_d - coulomb sign(theta_d) + tau_ext,
///   I_h = m (w^2 / 3 + t^2 / 12)  (box panel w x t x h about its vertical edge line at mid-thickness).
struct DoorSpec {
  std::string name;
  Eigen::Isometry3d hinge_pose = Eigen::Isometry3d::Identity();  ///< hinge frame: z = hinge axis, x along panel
  double width = 0.9, height = 2.0, thickness = 0.04, mass = 10.0;
  double stiffness = 0.0, damping = 0.0, coulomb = 0.0, rest_angle = 0.0, initial_angle = 0.0;
  double lower = -1.5, upper = 1.5;  ///< range (rad)
  double friction = 0.8;             ///< contact friction of the panel surface
  double HingeInertia() const { return mass * (width * width / 3.0 + thickness * thickness / 12.0); }
};

struct BallSpec {
  std::string name;
  double radius = 0.1, mass = 0.5, restitution = 0.5, friction = 0.5;
  Eigen::Vector3d position = Eigen::Vector3d::Zero(), velocity = Eigen::Vector3d::Zero();
  /// Grasp: a robot link (URDF frame) that holds the ball from the start, its centre at the frame's origin, until
  /// World::Release (docs/sim.md, "Grasp"); empty: a free ball at `position`.
  std::string attached_to;
  std::string key;  ///< key path in the world file for messages ("objects[2]")
};

struct BoxSpec {
  std::string name;
  Eigen::Vector3d size{0.3, 0.3, 0.3};
  double mass = 2.0, friction = 0.6, restitution = 0.0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

struct ImuSpec {
  std::string link;  ///< "" = root link
  NoiseSpec orientation, angular_velocity, linear_acceleration;  ///< orientation noise: rad per axis
};

struct EncoderSpec {
  NoiseSpec q, qd, tau;
};

/// Everything a world file says (validated when parsed).
struct WorldConfig {
  std::string source = "<config>";  ///< file name for messages
  double dt = 0.001;
  double gravity = -9.81;
  std::uint64_t seed = 1;
  int solver_iterations = 20;
  bool ground = true;
  double ground_friction = 0.8, ground_restitution = 0.0;
  // robot
  std::string urdf;  ///< absolute or relative to the world file (resolved by LoadWorldConfig)
  bool floating_base = true;
  Eigen::Isometry3d base_pose = Eigen::Isometry3d::Identity();
  std::vector<std::pair<std::string, double>> initial_joints;  ///< by name; unnamed joints start at 0
  std::vector<std::string> joint_order;  ///< vector order; empty = ALMA C order if present, else URDF order
  bool robot_collisions = true;
  double robot_friction = 1.0;  ///< multiplied by the other surface's friction (Bullet's combination rule)
  bool friction_anchors = true;  ///< Bullet friction anchors on the robot's colliders (no creep while sticking)
  double joint_damping_scale = 1.0, joint_friction_scale = 1.0;
  bool joint_limits = true;
  bool place_on_ground = false;  ///< lift the base so the lowest collision sphere centre sits at its radius
  std::vector<DoorSpec> doors;
  std::vector<BallSpec> balls;
  std::vector<BoxSpec> boxes;
  ImuSpec imu;
  EncoderSpec encoders;
};

/// Parses and validates a world file; errors name the file, the key and what was expected.
WorldConfig LoadWorldConfig(const std::string& path);
/// Same from YAML text; relative URDF paths resolve against `base_dir` (then the current directory).
WorldConfig ParseWorldConfig(const std::string& yaml, const std::string& source, const std::string& base_dir);

/// The data directory (config/worlds, config/robot live below it): the source tree, or share/alma of an
/// installed tree (alma::paths::DataDir()); for CLI defaults.
std::string SourceDir();

/// IMU reading (in the IMU frame = frame of the IMU link): orientation R_IS, angular velocity, proper acceleration.
struct ImuReading {
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d linear_acceleration = Eigen::Vector3d::Zero();
};

/// Ground truth of one scene object. Door: q = [theta], v = [theta_d]. Ball/box: q = [position (3), quat xyzw (4)],
/// v = [linear velocity in I (3), angular velocity in I (3)].
struct ObjectTruth {
  enum class Kind { kDoor, kBall, kBox } kind = Kind::kDoor;
  const char* name = "";  ///< points into the World (valid while it lives)
  int nq = 0, nv = 0;
  double q[7] = {0, 0, 0, 0, 0, 0, 0};
  double v[6] = {0, 0, 0, 0, 0, 0};
};

/// Result of World::Release (real-time safe, no exception): what happened to the grasp.
enum class GraspStatus {
  kReleased,         ///< the object was held and is free from the next step on
  kAlreadyReleased,  ///< the object was held and had been released before (a repeated command: nothing to do)
  kNotGrasped,       ///< the object exists but was never held (no attached_to)
  kUnknownObject,    ///< no object with that index / name
};
const char* ToString(GraspStatus status);

/// The simulated world. Step() is real-time safe (no allocation, no exceptions).
class World {
 public:
  explicit World(const WorldConfig& config);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const WorldConfig& Config() const { return config_; }
  /// The robot, with link frames brought up to date after steps (FramePose, CenterOfMass).
  BulletRobot& Robot() {
    SyncKinematics();
    return *robot_;
  }
  const BulletRobot& Robot() const {
    SyncKinematics();
    return *robot_;
  }
  int nj() const { return robot_->nj(); }
  const std::vector<std::string>& JointNames() const { return robot_->JointNames(); }

  /// Motor torques for the next steps (n_j, JointNames() order), clamped to the URDF effort limits when stepping.
  void SetJointTorques(const Eigen::Ref<const Eigen::VectorXd>& tau);
  /// Adds a world-frame force (N) at a world point for the next step only. target: a robot link name or an object
  /// name. Returns false if the target is unknown.
  bool ApplyExternalForce(const std::string& target, const Eigen::Vector3d& force_I, const Eigen::Vector3d& point_I);
  /// Same with resolved indices (real-time): robot link (Bullet index) or object index (ObjectIndex()).
  void ApplyRobotForce(int bullet_link, const Eigen::Vector3d& force_I, const Eigen::Vector3d& point_I);
  void ApplyObjectForce(int object, const Eigen::Vector3d& force_I, const Eigen::Vector3d& point_I);
  int ObjectIndex(const std::string& name) const;  ///< -1 if unknown
  int ObjectIndex(const char* name) const;         ///< same, allocation-free (real-time)

  /// Grasp (docs/sim.md): a ball with `attached_to` is held at its frame by a point-to-point constraint between
  /// the frame's body and the ball's centre (so the ball's mass and inertia load the arm) and does not collide
  /// with the robot. Release(i) drops the constraint before the next step; the ball collides with the robot again
  /// once its bounding box is clear of every robot collider's. Real-time safe.
  GraspStatus Release(int object);
  /// Whether object i is held by a robot frame now, and which frame ("" if none). Real-time safe.
  bool Held(int object) const;
  const char* GraspFrame(int object) const;

  /// Advances one fixed step dt: applies motor torques, joint damping, door spring/damper, external forces; steps
  /// Bullet (joint friction and door Coulomb friction as velocity-motor constraints, joint limits as limit
  /// constraints, contacts); updates the sensors.
  void Step();
  std::uint64_t StepCount() const { return steps_; }
  double Time() const { return static_cast<double>(steps_) * config_.dt; }
  std::int64_t TimeNs() const { return static_cast<std::int64_t>(steps_) * dt_ns_; }

  // Ground truth.
  void RobotState(Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v) const { robot_->GetState(q, v); }
  int NumObjects() const { return static_cast<int>(objects_.size()); }
  ObjectTruth Object(int i) const;  ///< real-time safe
  /// Contact points between object i and anything (robot, ground, objects) after the last step.
  int ContactPoints(int object) const;
  /// Contact points between the robot and anything after the last step.
  int RobotContactPoints() const;
  /// Registers a robot frame (URDF link) for ground-truth contact detection: after every step, contact points on
  /// that link's body within `radius` of the frame origin count for it. Returns its index (configure time only).
  int AddContactFrame(const std::string& link, double radius);
  /// Whether registered frame i touched anything in the last step, and the total contact force on the robot
  /// there (N, in I) from the solver's impulses.
  bool FrameInContact(int i) const { return contact_frames_[i].in_contact; }
  const Eigen::Vector3d& FrameContactForce(int i) const { return contact_frames_[i].force; }
  /// Applied (clamped) motor torques of the last step (n_j).
  const Eigen::VectorXd& AppliedTorques() const { return tau_applied_; }

  // Sensors (with noise and bias, updated by Step()).
  const ImuReading& Imu() const { return imu_; }
  const Eigen::VectorXd& EncoderQ() const { return enc_q_; }
  const Eigen::VectorXd& EncoderQd() const { return enc_qd_; }
  const Eigen::VectorXd& EncoderTau() const { return enc_tau_; }

  btMultiBodyDynamicsWorld& Bullet() { return *dyn_; }

 private:
  struct Impl;
  struct SceneObject;
  void UpdateSensors(bool first);
  void UpdateLimitConstraints();
  void SyncKinematics() const;
  void UpdateContactFrames();
  void UpdateGraspClearance();
  mutable bool kinematics_dirty_ = false;
  struct ContactFrame {
    std::string link;
    int bullet_link = -1;
    std::vector<int> child_links;  // Bullet links attached to bullet_link: a contact there near the frame counts
    double radius = 0.0;
    bool in_contact = false;
    Eigen::Vector3d force = Eigen::Vector3d::Zero();
  };
  std::vector<ContactFrame> contact_frames_;
  WorldConfig config_;
  std::int64_t dt_ns_ = 1000000;
  std::uint64_t steps_ = 0;
  std::unique_ptr<Impl> impl_;
  btMultiBodyDynamicsWorld* dyn_ = nullptr;
  std::unique_ptr<BulletRobot> robot_;
  std::vector<std::unique_ptr<SceneObject>> objects_;
  Eigen::VectorXd tau_cmd_, tau_applied_, damping_, effort_;
  Eigen::VectorXd enc_q_, enc_qd_, enc_tau_, qj_, qdj_;
  int imu_link_ = -1;
  Eigen::Isometry3d imu_T_body_link_ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d imu_prev_vel_ = Eigen::Vector3d::Zero();
  ImuReading imu_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace alma::sim
