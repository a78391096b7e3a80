#pragma once
/// Open-loop estimate of a manipulated object: the planner's object model (alma/planner/object_models.hpp, free
/// dynamics (2.8) and the generalized force Q = -J_o^T f of each contact (2.18)) integrated with the contact
/// forces the robot applies. The contacts (positions, velocities, forces on the robot, in I) are held constant
/// over one step. DDS-free, no allocation in Step().
#include "alma/estimator/force_equation.hpp"
#include "alma/estimator/kalman_filter.hpp"
#include "alma/planner/object_models.hpp"

#include <Eigen/Core>

#include <array>
#include <limits>
#include <memory>

namespace alma::estimator {

enum class ObjectIntegrator {
  kRk4,              ///< classical 4-stage Runge-Kutta on (q, v)
  kSemiImplicitEuler ///< v+ = v + dt vdot(q, v); q+ = q + dt v+
};

class ObjectEstimator {
 public:
  static constexpr int kMaxDof = planner::PairQuantities::kMaxDof;
  using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDof, 1>;

  /// Throws std::invalid_argument for a null model or a non-positive/non-finite dt.
  ObjectEstimator(std::unique_ptr<planner::ObjectModel> model, double dt,
                  ObjectIntegrator integrator = ObjectIntegrator::kRk4);

  /// Contacts farther than `max_gap` from the object (gap (2.13)/(2.14)) or, for a door, outside the panel (2.10)
  /// are ignored (default: every contact acts).
  void SetContactGate(double max_gap) { max_gap_ = max_gap; }
  /// Doors: the robot is on the -y_O side of the panel (a mirrored door, e.g. the simulator's convention with
  /// theta about +z mapped to theta_planner = -theta_sim); the gate measures the gap on that side.
  void SetMirroredContactSide(bool mirrored) { mirrored_ = mirrored; }
  /// Coulomb friction coefficient between the robot and a door panel (0: frictionless, the planner's (2.12)); used
  /// only to resolve a ForceEquation (Step). Throws std::invalid_argument unless finite and >= 0.
  void SetContactFriction(double mu);
  /// Below this tangential speed [m/s] a contact point counts as sticking: no friction direction is assumed.
  static constexpr double kSlidingSpeed = 0.01;
  /// Sets (q, v) (Dofs() entries each).
  void Reset(const Vector& q, const Vector& v);
  /// Advances by dt under `count` (<= 8) contacts (count 0: free motion). kBadInput on non-finite input or
  /// count > 8 (state unchanged).
  /// `dt` > 0 overrides the nominal step (e.g. the time between two sensor stamps; at most 1 s).
  /// `max_gaps` (count entries, optional): a contact gate per contact instead of SetContactGate's.
  /// `equations` (count entries, optional): for a planar object (a door), a contact with a valid ForceEquation
  /// pushes with the force of that equation resolved along the force's expected direction (ResolveAlong: the panel
  /// normal, tilted by SetContactFriction's friction against the contact velocity's sliding part) instead of its
  /// `force`.
  EstimatorStatus Step(const planner::ContactKinematics* contacts, int count, double dt = 0.0,
                       const double* max_gaps = nullptr, const ForceEquation* equations = nullptr);
  /// Geometric part of the contact gate at the current state: the gap of a contact point on the robot's side of
  /// the object ((2.13)/(2.14); the mirrored side for a mirrored door), or +infinity when the point is not on the
  /// robot's side or (doors) not on the panel (2.10). Does not allocate.
  double ContactGap(const planner::ContactKinematics& contact);
  /// The expected direction of a push on the robot at this contact (unit; zero for a non-planar object): the
  /// panel's normal towards the robot, tilted by the friction (SetContactFriction) against the contact velocity's
  /// sliding part. The part of an arm force its Jacobian does not see is resolved along it (ForceEquation).
  Eigen::Vector3d ForceDirection(const planner::ContactKinematics& contact);
  /// Non-penetration (2.13) as a measurement: a robot sphere (centre `position`, `radius`) on
  /// the robot's side of a door panel cannot be inside it, so the door is at least as open as that sphere puts it.
  /// When the sphere is deeper than `radius` in the estimated panel, the state moves (minimum norm, Newton on the
  /// gap) until the gap equals the radius, and the object's velocity loses its part that closes the gap (the panel
  /// does not move into the sphere; the sphere's own velocity is not given to it). A force estimate that lags a kick, or a stance foot holding a spring door, are bounded by
  /// where the limb is. Doors only (false otherwise, or when the sphere is off the panel, on the other side, or
  /// not deeper than its radius); returns whether the state moved. Does not allocate.
  bool KeepOutOfPanel(const Eigen::Vector3d& position, double radius);
  /// KeepOutOfPanel ignores a sphere closer to the hinge than this lever [m] (d gap / d theta), and turns the door
  /// by at most kMaxStep [rad] per call (the spheres move a little per estimator step; a larger jump is an outlier).
  static constexpr double kMinLever = 0.1;
  static constexpr double kMaxStep = 0.02;
  /// A point in the object frame O at the current state (doors: x along the panel, y_O its normal, z up).
  Eigen::Vector3d ObjectFrameCoordinates(const Eigen::Vector3d& point);

  const Vector& q() const { return q_; }
  const Vector& v() const { return v_; }
  int Dofs() const { return n_; }
  double dt() const { return dt_; }
  const planner::ObjectModel& model() const { return *model_; }
  /// Whether contact c (< 8) of the last Step passed the gate and acted.
  bool ContactActed(int c) const { return active_[c]; }

 private:
  /// vdot(q, v) under the held contacts (2.8): M_o^-1 (sum Q_c - b_o).
  void Acceleration(const Vector& q, const Vector& v, const planner::ContactKinematics* contacts, int count,
                    Vector& out);

  std::unique_ptr<planner::ObjectModel> model_;
  int n_;
  double dt_;
  ObjectIntegrator integrator_;
  /// PushDirection for the contact last evaluated into pair_.
  Eigen::Vector3d PushDirection(const Eigen::Vector3d& velocity) const;
  /// Evaluates pair_ for `contact` at (q_, v_) and its gap on the robot's side; false when the point is on the other
  /// side or off the panel (doors).
  bool GeometricGap(const planner::ContactKinematics& contact, double& gap);
  /// d gap / d q of the contact last evaluated into pair_, on the robot's side (mirrored: of -y - t/2).
  planner::PairQuantities::RowN GapJacobian() const;

  double max_gap_ = std::numeric_limits<double>::infinity();
  bool mirrored_ = false;
  double friction_ = 0.0;
  planner::ContactKinematics normal_contact_;  ///< a planar contact with its force reduced to the pushing normal part
  planner::ContactKinematics sphere_;          ///< KeepOutOfPanel's point
  std::array<Eigen::Vector3d, 8> normal_force_{};  ///< per contact: that normal force, at the start of the step
  std::array<bool, 8> active_{};  ///< gate result per contact at the start of the step (first 8 contacts)
  Vector q_, v_, k1q_, k1v_, k2q_, k2v_, k3q_, k3v_, k4q_, k4v_, qs_, vs_, Q_;
  planner::FreeDynamics free_;
  planner::PairQuantities pair_;
};

}  // namespace alma::estimator
