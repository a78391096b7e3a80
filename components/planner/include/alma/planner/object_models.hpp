#pragma once
/// Manipulated-object models of the contact-implicit planner: free dynamics (2.8), the generalized force of a
/// manipulation contact (2.15)/(2.18), the gap function (2.13)/(2.14) and the normal force (2.12).
///
/// Sign convention: f is the contact force acting ON THE ROBOT at the contact point r (world frame), as in (2.5);
/// the object receives -f, so its generalized force is Q = -J_o(r)^T f (2.18). The normal force lambda is the
/// component of f along the object's outward surface normal: lambda >= 0 means the object pushes the robot.
#include <Eigen/Core>

#include <memory>
#include <string>

namespace alma::planner {

enum class ObjectKind { kDoor, kBall, kBox };
const char* ToString(ObjectKind kind);

/// Door: a panel on a vertical hinge, a rotational mass-spring-damper (thesis 3.1):
///   I_h theta_dd = -k (theta - theta_rest) - d theta_d + Q,  I_h = m (w^2 / 3 + t^2 / 12) (thin box about its edge).
/// Object frame O: origin on the hinge axis at floor height, x_O along the panel towards its free edge, y_O the
/// surface normal on the side the robot pushes from, z_O up. theta = 0 is the closed pose; theta > 0 opens the door
/// away from the robot (rotation about -z_O). R_IO = Rz(yaw - theta).
struct DoorParameters {
  Eigen::Vector3d hinge_position = Eigen::Vector3d::Zero();  ///< point on the hinge axis at floor height, in I
  double yaw = 0.0;            ///< direction of x_O (towards the free edge) at theta = 0, about z_I [rad]
  double width = 0.9;          ///< [m]
  double height = 2.0;         ///< [m]
  double thickness = 0.04;     ///< [m]
  double mass = 10.0;          ///< [kg]
  double stiffness = 0.0;      ///< k [N m / rad]
  double damping = 2.0;        ///< d [N m s / rad]
  double rest_angle = 0.0;     ///< theta_rest [rad]
  double frame_margin = 0.0;   ///< contact allowed for s in [margin, width - margin] (door-frame constraint, 2.10)
  double HingeInertia() const { return mass * (width * width / 3.0 + thickness * thickness / 12.0); }
};

/// Ball: a point mass under gravity (thesis 3.4.2). q_o = position in I (3), v_o = velocity (3).
/// The gap is the smoothed distance between contact point and centre (2.14); pulling is allowed, so lambda is the
/// smoothed force magnitude.
struct BallParameters {
  double mass = 0.5;
  double radius = 0.05;
  double gap_smoothing = 1e-3;    ///< epsilon of sqrt(|r|^2 + eps^2) - eps [m]
  double force_smoothing = 1e-1;  ///< epsilon of the smoothed force magnitude [N]
};

/// Box payload sliding on flat ground with smoothed Coulomb friction; q_o = planar position (x, y) of its centre,
/// v_o its velocity. The robot pushes the face whose outward normal is `push_normal_yaw` (fixed, no rotation).
struct BoxParameters {
  Eigen::Vector3d size = Eigen::Vector3d(0.4, 0.4, 0.4);
  double mass = 5.0;
  double friction = 0.3;
  double push_normal_yaw = 3.14159265358979323846;  ///< outward normal of the pushed face, about z [rad]
  double velocity_smoothing = 0.05;                  ///< tanh smoothing of Coulomb friction [m/s]
};

/// Inputs of one manipulation contact, all in the world frame.
struct ContactKinematics {
  Eigen::Vector3d position;  ///< r_c
  Eigen::Vector3d velocity;  ///< rdot_c
  Eigen::Vector3d force;     ///< f_c (on the robot)
};

/// Value and first derivatives of the contact quantities of one (contact point, object) pair.
/// Derivatives are w.r.t. q_o (n), v_o (n), r (3), rdot (3), f (3); n = object DoFs (max 3).
struct PairQuantities {
  static constexpr int kMaxDof = 3;
  using RowN = Eigen::Matrix<double, 1, Eigen::Dynamic, Eigen::RowMajor, 1, kMaxDof>;
  using MatN = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof, kMaxDof>;
  using MatN3 = Eigen::Matrix<double, Eigen::Dynamic, 3, 0, kMaxDof, 3>;
  using VecN = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;

  double gap = 0;           ///< phi (2.13)/(2.14)
  RowN dgap_dq;  Eigen::RowVector3d dgap_dr;
  double gap_rate = 0;      ///< phidot
  RowN dgaprate_dq, dgaprate_dv;  Eigen::RowVector3d dgaprate_dr, dgaprate_drdot;
  double normal_force = 0;  ///< lambda (2.12)
  RowN dlambda_dq;  Eigen::RowVector3d dlambda_df;
  VecN generalized_force;   ///< Q = -J_o(r)^T f, n (2.18)
  MatN dQ_dq;  MatN3 dQ_dr, dQ_df;
  Eigen::Vector2d tangential_force;   ///< geometric objects: force along the surface (zero: frictionless contact)
  Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kMaxDof> dtangential_dq;
  Eigen::Matrix<double, 2, 3> dtangential_df;
  Eigen::Vector3d frame_coordinates;  ///< r expressed in O (door-frame constraint), derivatives below
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxDof> dframe_dq;
  Eigen::Matrix3d dframe_dr;
};

/// Free dynamics of the object: vdot = M_o^{-1} (Q - b_o(q, v)) with first derivatives (2.8).
struct FreeDynamics {
  PairQuantities::MatN inverse_mass;  ///< M_o^{-1}
  PairQuantities::VecN bias;          ///< b_o
  PairQuantities::MatN dbias_dq, dbias_dv;
};

/// One manipulated object. Implementations are small value types; evaluation allocates nothing.
class ObjectModel {
 public:
  virtual ~ObjectModel() = default;
  virtual ObjectKind Kind() const = 0;
  virtual int Dofs() const = 0;
  /// Geometric objects (door, box) carry the no-penetration phi >= 0 and no-pulling lambda >= 0 constraints;
  /// point-mass objects do not (2.14).
  virtual bool IsGeometric() const = 0;
  /// Door-frame constraint (2.10) applies (doors only).
  virtual bool HasContactFrame() const { return false; }
  /// Width/height of the contact frame (valid if HasContactFrame()).
  virtual Eigen::Vector2d ContactFrameSize() const { return Eigen::Vector2d::Zero(); }
  virtual double FrameMargin() const { return 0.0; }
  virtual void EvaluateFree(const double* q, const double* v, FreeDynamics& out) const = 0;
  virtual void EvaluatePair(const double* q, const double* v, const ContactKinematics& contact,
                            PairQuantities& out) const = 0;
  /// Position of the object's reference point in I (door: centre of the panel; ball/box: centre), for plots/cost.
  virtual Eigen::Vector3d ReferencePoint(const double* q) const = 0;
};

std::unique_ptr<ObjectModel> MakeDoor(const DoorParameters& parameters);
std::unique_ptr<ObjectModel> MakeBall(const BallParameters& parameters);
std::unique_ptr<ObjectModel> MakeBox(const BoxParameters& parameters);

/// Pre-size a PairQuantities / FreeDynamics for an object with n DoFs (call at configure time).
void ResizeFor(int n, PairQuantities& quantities);
void ResizeFor(int n, FreeDynamics& dynamics);

}  // namespace alma::planner
