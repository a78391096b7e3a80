#pragma once
/// Configuration of the contact-implicit planner: everything that defines the optimal control problem (2.1)
/// is data, built from YAML (see planner_config_yaml.hpp and docs/planner.md): robot, contact points, objects,
/// weights, gait. Adding a contact point or an object needs no recompiling.
#include "alma/planner/gait.hpp"
#include "alma/planner/object_models.hpp"

#include <Eigen/Core>

#include <array>
#include <limits>
#include <string>
#include <vector>

namespace alma::planner {

/// A manipulated object with its model parameters, initial state and target (alpha3 term of (2.4)).
struct ObjectConfig {
  std::string id;
  ObjectKind kind = ObjectKind::kDoor;
  DoorParameters door;
  BallParameters ball;
  BoxParameters box;
  Eigen::VectorXd initial_position, initial_velocity;  ///< n_dof each
  Eigen::VectorXd target_position, target_velocity;    ///< n_dof each
  double position_weight = 200.0;                      ///< Q_o (position part), per DoF
  double velocity_weight = 5.0;                        ///< Q_o (velocity part), per DoF
  /// > 0: the position reference moves from the initial position to the target at this speed (DoF units per
  /// second, along the straight line in the object's coordinates), the velocity reference along with it; 0: the
  /// target at all times (a step). A step makes the optimal push a kick and a coast (the door's rest angle then
  /// depends on the impulse alone); a ramp makes it a sustained push that the MPC can stop at the target.
  double target_speed = 0.0;
  /// > 0 with target_speed: the ramp ends in an exponential approach with this time constant [s] (the reference
  /// speed is the remaining distance / target_settle_time, at most target_speed). A door without spring coasts
  /// I v / d further once released; with target_settle_time = I / d a door that follows the reference comes to
  /// rest at the target when let go (a linear ramp at 0.6 rad/s to 0.5 rad overshoots by itself).
  double target_settle_time = 0.0;
  /// With target_speed: the task time [s] at which the ramp starts (the reference holds the initial position
  /// until then), e.g. time for the arm to reach the object before it has to move it.
  double target_start_time = 0.0;
  /// Terminal weight on where the object comes to rest if released after the horizon (door without spring: coast
  /// angle; ball: ballistic landing point on the ground); < 0 means position_weight.
  double rest_weight = -1.0;
  /// Ball only: running weight on the ballistic landing point (where the ball would land if it flew freely from
  /// the node's state). The landing point is invariant in free flight, so this term is constant once the ball is
  /// thrown and rewards reaching a good throw early (no procrastination of the release to the horizon's end).
  double landing_weight = 0.0;
  /// Ball only: task time [s, absolute] from which the landing point is scored (running and terminal terms): the
  /// ball must be on its way by then. Absolute, so the receding horizon cannot postpone the throw (a terminal
  /// landing term alone credits a held ball as if released at the horizon's end, and the release never comes).
  double landing_time = 0.0;
  /// Ball only: start held at this contact frame (initial position = the frame's position), e.g. ARM_EE.
  std::string attached_to;
  /// Ball only, [m] > 0: once the measured gap of every pair on the ball exceeds this, the ball is thrown for good:
  /// no manipulation force on it at any node from then on (a flying ball is not caught back). The release time
  /// itself stays the planner's choice. 0: off.
  double release_gap = 0.0;
  /// Weight of this object's complementarity slacks (2.11); < 0 means planner.weights.slack. The gap and force
  /// scales differ between objects (a held ball against a pushed door), and so does the price of force at a distance.
  double slack_weight = -1.0;
  double RestWeight() const { return rest_weight < 0 ? position_weight : rest_weight; }
  double SlackWeight(double planner_slack) const { return slack_weight < 0 ? planner_slack : slack_weight; }
  int Dofs() const { return kind == ObjectKind::kDoor ? 1 : (kind == ObjectKind::kBall ? 3 : 2); }
};

/// How the manipulation contact of a (contact point, object) pair is modelled.
enum class ContactModel {
  kComplementarity,  ///< relaxed complementarity (2.11): the solver chooses when and where to touch
  kMultiPhase,       ///< baseline of 3.4.2: closed contact until `switch_time`, open afterwards
};

/// Weights of the cost (2.4). Diagonal matrices given by their diagonals.
struct CostWeights {
  std::array<double, 3> alpha{0.0, 1.0, 1.0};           ///< task modes alpha1 (EE), alpha2 (robot), alpha3 (object)
  Eigen::Vector3d ee_position = Eigen::Vector3d::Constant(50.0);     ///< Q_ee_p
  Eigen::Vector3d ee_orientation = Eigen::Vector3d::Constant(1.0);   ///< Q_ee_o
  Eigen::Matrix<double, 6, 1> momentum = Eigen::Matrix<double, 6, 1>::Constant(1.0);      ///< Q_r on h_com
  Eigen::Matrix<double, 6, 1> base = (Eigen::Matrix<double, 6, 1>() << 50, 50, 200, 50, 100, 100).finished(); ///< Q_r on q_b
  double leg_joint = 5.0;   ///< Q_r on leg joints
  double arm_joint = 0.5;   ///< Q_r on arm joints
  double lifted_leg_joint = 0.5;  ///< Q_r on the joints of a leg whose foot is not in stance (paw-up, swing)
  double gait_force = 1e-3;         ///< R on f_g
  double manipulation_force = 1e-3; ///< R on f_m
  /// Per manipulation contact point (planner.contacts order): factor on manipulation_force, e.g. a foot push
  /// that is cheaper than an arm push (thesis 3.2); empty: 1 for every contact.
  std::vector<double> manipulation_force_scale;
  double leg_joint_velocity = 0.1;  ///< R on v_j (legs)
  double arm_joint_velocity = 0.05; ///< R on v_j (arm)
  /// > 0: cost on the arm joint accelerations (v_a,k - v_a,k-1) / dt (the state then carries v_a,k-1, layout.hpp,
  /// started from the measured arm joint velocities); 0: off, the arm's velocities may jump between nodes.
  double arm_joint_acceleration = 0.0;
  double slack = 1e3;               ///< R on the complementarity slacks p (2.11)
  double slack_l1 = 0.0;            ///< weight of a smoothed l1 (exact) penalty on the slacks
  double slack_l1_smoothing = 1e-3; ///< its smoothing [N m]
  /// One-sided quadratic penalty w min(0, phi)^2 on the gap of planar objects, next to the barrier of phi >= 0
  /// (2.11): the force is an input, so nothing else makes a penetration cost anything.
  double penetration = 1e9;
  /// Approach speed near planar objects: approach_speed * exp(-phi / approach_distance) * min(0, phidot)^2. The arm
  /// is kinematic in (2.3); on the robot its momentum at impact is real (docs/planner.md). 0: off.
  double approach_speed = 0.0;
  double approach_distance = 0.05;  ///< [m]
  double terminal_scale = 10.0;     ///< Phi_f = terminal_scale * (state terms of Phi)
};

/// Constraint settings (2.9), (2.10), (2.11).
struct ConstraintSettings {
  double friction_coefficient = 0.7;  ///< mu_s
  double friction_epsilon = 5.0;      ///< eps of the smoothed cone [N]
  bool arm_velocity_limits = true;    ///< (2.10) first row
  bool joint_position_limits = true;  ///< keep q_j inside the URDF limits
  bool door_frame = true;             ///< (2.10) third row: contact only inside the door frame
  bool arm_torque_limits = true;      ///< (2.10) second row: |g(q) + J_m^T f_m| <= tau_max on the arm joints
  double arm_torque_scale = 1.0;      ///< tau_max = this * the URDF effort limit
  /// [N m] > 0: phi lambda <= this bound for planar objects (Scholtes' relaxation of the complementarity (2.11),
  /// an inequality next to the penalised slack p1), so a pushing force needs contact; 0: off (the slack alone).
  /// Experimental (docs/planner.md): 0.02 pushes in contact for the default door, diverges for other doors.
  double complementarity_bound = 0.0;
  /// [m] > 0: at the first node, whose state is the measured one, a pair whose gap exceeds this is open and
  /// (2.11) holds exactly there: f_m = 0 and p = 0 (linear in u, nothing to relax). The slack relaxation stays on
  /// the predicted nodes, where it lets the solver find the contact. 0: off.
  double open_contact_gap = 0.01;
  double joint_limit_margin = 0.05;   ///< [rad] inside the URDF range
  double bound_barrier_mu = 1e-2;     ///< relaxed barrier of the simple bounds (joint limits, arm velocities)
  double bound_barrier_delta = 1e-3;
};

/// The complete planner configuration.
struct PlannerConfig {
  std::string urdf_path;
  std::vector<std::string> foot_frames{"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"};  ///< gait contacts, n_g = 4
  std::vector<std::string> manipulation_frames{"ARM_EE"};  ///< manipulation contact points, n_mp
  /// Radius of the limb's surface around each manipulation point (e.g. the end-effector sphere): the gap to a
  /// planar object (2.13) is measured from that surface. Empty: all zero (points, as in the thesis).
  std::vector<double> manipulation_radii;
  std::string end_effector_frame = "ARM_EE";              ///< r_IE of the alpha1 term
  std::vector<ObjectConfig> objects;
  ContactModel contact_model = ContactModel::kComplementarity;
  double multi_phase_switch_time = 0.5;  ///< [s] for ContactModel::kMultiPhase

  double horizon = 1.0;  ///< T [s]
  double dt = 1.0 / 60;  ///< node spacing [s]; N = round(T / dt)
  std::string gait = "stance";  ///< a named gait (Gait::FromName), or "custom" with gait_phases
  std::vector<GaitPhase> gait_phases;  ///< custom mode schedule (gait: {phases: [...]}), one period
  double gait_swing_height = 0.08;     ///< [m] custom schedule: apex of a swinging foot
  double gait_lead_in = 0.0;  ///< [s] all feet stand this long before the gait starts (Gait::SetLeadIn)
  double paw_height = 0.0;    ///< [m] paw-up gaits: height the lifted foot is raised to
  /// A one-time gait switch (e.g. trot, then paw-up once the foot is needed, thesis 3.2): from task time
  /// gait_switch_time on the feet follow the named gait gait_switch_to (Gait::SwitchAt); infinite: no switch.
  double gait_switch_time = std::numeric_limits<double>::infinity();
  std::string gait_switch_to;

  CostWeights weights;
  ConstraintSettings constraints;

  // Robot references (alpha2 term) and initial state; joints in model order (docs/notation.md).
  Eigen::Vector3d base_position{0, 0, 0.55};
  Eigen::Vector3d base_euler_zyx{0, 0, 0};  ///< yaw, pitch, roll
  Eigen::VectorXd nominal_joints;           ///< reference q_j* (n_a); empty: all zero
  Eigen::Vector3d base_target_position{0, 0, 0.55};
  Eigen::Vector3d base_target_euler_zyx{0, 0, 0};
  /// [m/s] > 0: the base position reference moves from base_position to base_target_position at this horizontal
  /// speed (a reference trajectory, as a walking command gives); 0: the target itself from the start (a step).
  double base_target_speed = 0.0;
  Eigen::Vector3d ee_target_position{0.8, 0, 0.6};
  Eigen::Vector3d ee_target_euler_zyx{0, 0, 0};

  int Nodes() const { return static_cast<int>(horizon / dt + 0.5); }
  int NumPairs() const { return static_cast<int>(manipulation_frames.size() * objects.size()); }  ///< n_cio
};

}  // namespace alma::planner
