#pragma once
// URDF -> Bullet Featherstone multibody (double precision), exposed in the conventions of docs/notation.md.
//
//   q = [r_IB (3), quat of R_IB as (x, y, z, w) (4), q_j (n_j)]       (floating base; fixed base: q = q_j)
//   v = [v_B (3) velocity of the root-link ORIGIN in I, omega_B (3) in I, qd_j (n_j)]
//   M(q) vdot + b(q, v) = tau      (tau = [f_B (3) force at the base origin in I, m_B (3) moment about the
//                                   base origin in I, tau_j (n_j)]; gravity inside b)
//
// Bullet keeps every body in a frame at its centre of mass with principal axes; this class converts between that
// and the URDF link frames (origin offsets, rotated inertial frames, CoM-vs-origin base velocity/acceleration).
// Joint vectors follow a caller-chosen joint order (SetJointOrder), Bullet's own order by default.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <vector>

class btMultiBody;
class btMultiBodyDynamicsWorld;
class btMultiBodyLinkCollider;
class btCollisionShape;

namespace alma::sim {

/// Throws std::runtime_error unless the compiled headers and the linked Bullet libraries are double precision
/// (sizeof(btScalar) == sizeof(double) and a runtime computation in the library that float would round).
void CheckBulletDoublePrecision();

/// Joint data read from the URDF (Bullet itself ignores damping, friction and limits; the world models them).
struct JointInfo {
  std::string name;
  std::string child_link;
  enum class Type { kRevolute, kContinuous, kPrismatic } type = Type::kRevolute;
  double lower = 0.0, upper = 0.0;  ///< position limits (rad or m); only meaningful when has_limits
  bool has_limits = false;
  double effort = 0.0;    ///< |tau| limit (N m or N), 0 = none
  double velocity = 0.0;  ///< |qd| limit, 0 = none
  double damping = 0.0;   ///< viscous damping (N m s / rad)
  double friction = 0.0;  ///< Coulomb friction (N m)
};

struct BulletRobotOptions {
  bool floating_base = true;  ///< false: the root link is welded to the world at base_pose
  Eigen::Isometry3d base_pose = Eigen::Isometry3d::Identity();  ///< root link pose in I (fixed base: forever)
  bool merge_fixed_links = true;  ///< weld fixed-joint children into their parent's Bullet body (faster)
  bool collision_shapes = true;  ///< build colliders from URDF <collision> boxes, cylinders, spheres
  double gravity_z = -9.81;      ///< used by NonlinearEffects / ForwardDynamics
};

/// A robot as a Bullet btMultiBody built from a URDF. Not thread-safe; the dynamics queries overwrite the
/// multibody's state (they set q, v first) and clear its accumulated forces.
class BulletRobot {
 public:
  /// Parses a URDF file. Throws std::runtime_error naming the file and element on bad input.
  static std::unique_ptr<BulletRobot> FromUrdfFile(const std::string& path, const BulletRobotOptions& options = {});
  /// Parses URDF text; `source` names it in error messages.
  static std::unique_ptr<BulletRobot> FromUrdfString(const std::string& xml, const BulletRobotOptions& options = {},
                                                     const std::string& source = "<string>");
  ~BulletRobot();
  BulletRobot(const BulletRobot&) = delete;
  BulletRobot& operator=(const BulletRobot&) = delete;

  bool FloatingBase() const { return floating_; }
  int nq() const { return (floating_ ? 7 : 0) + nj(); }
  int nv() const { return (floating_ ? 6 : 0) + nj(); }
  int nj() const { return static_cast<int>(joints_.size()); }
  double TotalMass() const { return total_mass_; }
  const std::string& Name() const { return name_; }
  const std::string& RootLink() const { return root_link_; }

  /// Actuated (revolute, continuous, prismatic) joint names in Bullet's order (depth-first URDF tree).
  const std::vector<std::string>& BulletJointNames() const { return bullet_joint_names_; }
  /// Joint names in the order used by every q_j / qd_j / tau_j vector of this class.
  const std::vector<std::string>& JointNames() const { return order_names_; }
  /// Sets the joint order used for vectors; `names` must be a permutation of BulletJointNames() (throws).
  void SetJointOrder(const std::vector<std::string>& names);
  /// Joint data in the current joint order.
  const JointInfo& Joint(int j) const { return joints_[order_[j]]; }

  /// Link (URDF link) names, including fixed-joint children; every one is a frame for FramePose().
  const std::vector<std::string>& LinkNames() const { return link_names_; }
  bool HasLink(const std::string& name) const;
  /// Bullet link index of a URDF link (-1 = base). Throws for an unknown name.
  int BulletLinkIndex(const std::string& link) const;

  /// Neutral configuration: base at the origin with identity orientation, joints at 0 (nq).
  Eigen::VectorXd Neutral() const;

  /// Writes (q, v) into the multibody and updates link and collider world transforms.
  /// The quaternion is normalised. Sizes nq, nv (asserted).
  void SetState(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v);
  /// Reads (q, v) from the multibody (e.g. after world steps). Sizes nq, nv.
  void GetState(Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v) const;
  /// Joint positions/velocities only (n_j each), current joint order.
  void GetJointState(Eigen::Ref<Eigen::VectorXd> q_j, Eigen::Ref<Eigen::VectorXd> qd_j) const;

  /// Forward dynamics vdot = M^-1 (tau - b) (nv) with generalized forces tau (nv, see file comment) and gravity,
  /// through Bullet's articulated-body algorithm (computeAccelerationsArticulatedBodyAlgorithmMultiDof, dt = 0).
  void ForwardDynamics(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v,
                       const Eigen::Ref<const Eigen::VectorXd>& tau, Eigen::Ref<Eigen::VectorXd> vdot);
  /// Mass matrix M(q) (nv x nv), from M^-1 built column by column with ForwardDynamics at v = 0 without gravity.
  Eigen::MatrixXd MassMatrix(const Eigen::Ref<const Eigen::VectorXd>& q);
  /// Nonlinear effects b(q, v) = -M(q) FD(q, v, 0) (nv): Coriolis, centrifugal and gravity.
  Eigen::VectorXd NonlinearEffects(const Eigen::Ref<const Eigen::VectorXd>& q,
                                   const Eigen::Ref<const Eigen::VectorXd>& v);

  /// World pose T_IL of a URDF link frame (origin and axes of the URDF link) at the current state.
  Eigen::Isometry3d FramePose(const std::string& link) const;
  /// World position of the whole-body centre of mass at the current state.
  Eigen::Vector3d CenterOfMass() const;

  /// Recomputes link and collider world transforms from the multibody's joint positions (call after stepping
  /// a world before FramePose / CenterOfMass).
  void UpdateKinematics();

  /// Adds the multibody and its colliders to a world (the robot keeps ownership; remove before destruction).
  void AddToWorld(btMultiBodyDynamicsWorld& world, int collision_group = 1, int collision_mask = -1);
  void RemoveFromWorld(btMultiBodyDynamicsWorld& world);
  btMultiBody& MultiBody() { return *mb_; }
  const btMultiBody& MultiBody() const { return *mb_; }
  /// Bullet link index of actuated joint j (current order).
  int JointBulletLink(int j) const { return joints_bullet_link_[order_[j]]; }
  /// Adds a world-frame force (N) at a world point to a URDF link (accumulates until the next world step or
  /// ClearForces). Real-time safe.
  void ApplyExternalForce(int bullet_link, const Eigen::Vector3d& force_I, const Eigen::Vector3d& point_I);
  void ClearForces();
  /// Colliders built from the URDF (owned by this object); shape-less bodies get a placeholder collider that
  /// collides with nothing (Bullet needs a collider per link to solve that link's joint constraints).
  const std::vector<btMultiBodyLinkCollider*>& Colliders() const { return colliders_; }
  /// Lowest world z of all collider bounding boxes at the current state (+inf without colliders).
  double LowestColliderZ() const;

 private:
  BulletRobot() = default;
  struct Frame {          // a URDF link: Bullet body + offset of the URDF link frame in that body's frame
    int bullet_link = -1; // -1 base
    Eigen::Isometry3d T_body_link = Eigen::Isometry3d::Identity();
  };
  void RunAba(Eigen::Ref<Eigen::VectorXd> vdot, bool gravity);
  void ApplyGeneralizedForce(const Eigen::Ref<const Eigen::VectorXd>& tau);

  std::string name_, root_link_;
  bool floating_ = true;
  double gravity_z_ = -9.81;
  double total_mass_ = 0.0;
  btMultiBody* mb_ = nullptr;
  std::vector<JointInfo> joints_;            // Bullet order
  std::vector<int> joints_bullet_link_;      // Bullet order
  std::vector<std::string> bullet_joint_names_;
  std::vector<int> order_;                   // order_[j] = Bullet-order index of caller joint j
  std::vector<std::string> order_names_;
  std::vector<std::string> link_names_;
  std::vector<Frame> frames_;                // parallel to link_names_
  std::vector<double> body_mass_;            // per Bullet body (0 = base, i+1 = Bullet link i)
  Eigen::Isometry3d T_base_body_ = Eigen::Isometry3d::Identity();  // root link frame -> Bullet base frame
  std::vector<btMultiBodyLinkCollider*> colliders_;
  std::vector<btMultiBodyLinkCollider*> placeholders_;  // colliders of shape-less bodies (collide with nothing)
  std::vector<btCollisionShape*> shapes_;
  struct Scratch;
  std::unique_ptr<Scratch> scratch_;
};

}  // namespace alma::sim
