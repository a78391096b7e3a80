#pragma once
// The robot model: a kinematic tree with an optional floating base, built from a URDF through urdfdom.
// Conventions (docs/notation.md): q = [r_IB (3), quat_IB (x y z w) (4), q_j (n_j)], v = [v_B in I (3),
// omega_B in I (3), qd_j (n_j)]; for a fixed base q = q_j, v = qd_j. Joints are ordered depth-first; children of
// a link are visited in ModelOptions::joint_order, then alphabetically. Fixed joints are merged: their links'
// inertias are lumped into the moving body, the links are kept as frames.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <stdexcept>
#include <string>
#include <vector>

namespace alma::model {

/// Thrown for bad input (malformed URDF, bad inertia, unsupported joint, unknown frame). The message names the
/// source file and the element.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ModelOptions {
  bool floating_base = true;  ///< add a 6-DoF free joint between I and the URDF root link
  /// Preferred visiting order of a link's children (joint names); children not listed follow alphabetically.
  /// Empty: the ALMA C notation order (docs/notation.md, NotationJointOrder()), which also orders any robot that
  /// uses those names (e.g. ANYmal's LF, RF, LH, RH legs). A non-empty list must name existing movable joints.
  std::vector<std::string> joint_order;
  /// ALMA C: floating base, notation order (the same as the defaults, spelled out).
  static ModelOptions AlmaC();
};

/// LF_HAA LF_HFE LF_KFE RF_... RH_KFE ARM_SH_ROT ... ARM_WR_ROT (docs/notation.md).
const std::vector<std::string>& NotationJointOrder();

enum class JointType { kRevolute, kPrismatic };

/// One moving body: the links rigidly attached to one movable joint (or to the root).
struct Body {
  std::string name;        ///< URDF link name of the child link of the joint (root: root link)
  std::string joint_name;  ///< empty for the root
  int parent = -1;         ///< parent body index (-1 for the root, body 0)
  JointType type = JointType::kRevolute;
  Eigen::Matrix3d placement_rotation = Eigen::Matrix3d::Identity();  ///< joint frame in parent body frame
  Eigen::Vector3d placement_translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit joint axis in the body (= joint) frame
  double mass = 0.0;                                ///< lumped mass of the body
  Eigen::Vector3d com = Eigen::Vector3d::Zero();    ///< lumped CoM in the body frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  ///< lumped rotational inertia about the CoM, body axes
  int idx_q = -1, idx_v = -1;                       ///< index of the joint coordinate in q and v (-1: root)
};

/// A named frame rigidly attached to a body (every URDF link is one).
struct Frame {
  std::string name;
  int body = 0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< frame axes in body frame
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();   ///< frame origin in body frame
};

/// Immutable robot model. Create with FromUrdfFile / FromUrdfString; create a Data<Scalar> workspace from it.
class Model {
 public:
  static Model FromUrdfFile(const std::string& path, const ModelOptions& options = {});
  /// source_name is used in error messages (e.g. the file the string came from).
  static Model FromUrdfString(const std::string& xml, const ModelOptions& options = {},
                              const std::string& source_name = "<urdf string>");

  const std::string& name() const { return name_; }
  const std::string& source() const { return source_; }
  bool floating_base() const { return floating_base_; }
  int nq() const { return nq_; }
  int nv() const { return nv_; }
  int nj() const { return static_cast<int>(bodies_.size()) - 1; }  ///< number of actuated (1-DoF) joints
  int nv_base() const { return floating_base_ ? 6 : 0; }
  int num_bodies() const { return static_cast<int>(bodies_.size()); }
  const std::vector<Body>& bodies() const { return bodies_; }
  const std::vector<Frame>& frames() const { return frames_; }
  const std::vector<std::string>& joint_names() const { return joint_names_; }  ///< n_j, in q_j order
  double total_mass() const { return total_mass_; }
  const Eigen::Vector3d& gravity() const { return gravity_; }  ///< (0, 0, -9.81) in I

  /// Joint limits from the URDF (n_j each; +-inf where the URDF has none, e.g. continuous joints).
  const Eigen::VectorXd& lower_position_limit() const { return lower_; }
  const Eigen::VectorXd& upper_position_limit() const { return upper_; }
  const Eigen::VectorXd& velocity_limit() const { return velocity_limit_; }
  const Eigen::VectorXd& effort_limit() const { return effort_limit_; }

  /// Frame index by name; throws ModelError "<source>: frame 'X' not found; known frames: ..." otherwise.
  int FrameIndex(const std::string& name) const;
  bool HasFrame(const std::string& name) const;
  /// Joint index in q_j (0..n_j-1); throws ModelError when unknown.
  int JointIndex(const std::string& name) const;

  /// q with the base at the origin, identity orientation and joints at 0 (clamped into their limits).
  Eigen::VectorXd Neutral() const;
  /// Body indices on the path from body i up to (excluding) the root, i first.
  const std::vector<int>& Support(int body) const { return support_[body]; }
  /// Body indices of the subtree of body i, i first (depth-first, so bodies i..subtree_end(i)-1).
  int SubtreeEnd(int body) const { return subtree_end_[body]; }

 private:
  std::string name_, source_;
  bool floating_base_ = true;
  int nq_ = 0, nv_ = 0;
  std::vector<Body> bodies_;
  std::vector<Frame> frames_;
  std::vector<std::string> joint_names_;
  std::vector<std::vector<int>> support_;
  std::vector<int> subtree_end_;
  double total_mass_ = 0.0;
  Eigen::Vector3d gravity_{0.0, 0.0, -9.81};
  Eigen::VectorXd lower_, upper_, velocity_limit_, effort_limit_;
};

/// Names of frames that are potential contacts: those ending in _FOOT, then _EE, then _ELBOW (frame order within).
std::vector<std::string> DefaultContactFrames(const Model& model);

}  // namespace alma::model
