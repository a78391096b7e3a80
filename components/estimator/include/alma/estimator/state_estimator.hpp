#pragma once
/// Base state estimator of ALMA C: IMU orientation + leg kinematics (model FK) + LinearKalmanFilter, with contact
/// flags from a schedule or from the estimated foot forces. DDS-free; EstimatorComponent adapts the messages.
#include "alma/estimator/force_equation.hpp"
#include "alma/estimator/kalman_filter.hpp"
#include "alma/model/data.hpp"
#include "alma/model/model.hpp"

#include <Eigen/Geometry>

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace alma::estimator {

constexpr int kNumJoints = 18;  ///< n_a, docs/notation.md joint order
constexpr int kNumFeet = 4;     ///< LF RF LH RH
constexpr int kMaxManipulationFrames = 8;  ///< capacity of EstimatedState::manipulation
using JointVector = Eigen::Matrix<double, kNumJoints, 1>;

enum class ContactSource {
  kSchedule,  ///< contact flags are given by the caller (gait schedule / parameter)
  kForce      ///< foot i in contact when the estimated normal force f_z exceeds contact_force_threshold
};

struct EstimatorParameters {
  KalmanParameters kalman;
  std::array<std::string, kNumFeet> foot_frames{{"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"}};
  ContactSource contact_source = ContactSource::kSchedule;
  /// Radius rho of the spherical feet (the foot frame is the sphere centre); rolling without slipping moves the
  /// centre with omega_F x (rho e_z). 0: point feet.
  double foot_radius = 0.0;
  double contact_force_threshold = 20.0;  ///< [N], kForce
  /// kForce: a stance foot is fully trusted once it carries this fraction of the four feet's total normal force;
  /// below, its trust (KalmanInput::load_trust) falls linearly to 0 at contact_force_threshold. 0: every stance
  /// foot fully trusted.
  double contact_full_load_fraction = 0.2;
  /// valid (converged) after this many updates and when the base velocity std is below the bound.
  int convergence_updates = 100;
  double convergence_velocity_std = 0.05;  ///< [m/s]
  double initial_base_x = 0.0, initial_base_y = 0.0;  ///< [m], base x/y at initialization (not observable)
  /// Manipulation contact frame whose force is estimated from the arm torques (empty: none); used only when
  /// manipulation_frames is empty.
  std::string manipulation_frame = "ARM_EE";
  /// Candidate manipulation contacts (at most kMaxManipulationFrames): arm frames (their chain is on the arm joints
  /// 12..17, e.g. ARM_EE, ARM_ELBOW) and feet (foot_frames). Empty: {manipulation_frame}.
  std::vector<std::string> manipulation_frames;
  double manipulation_force_threshold = 5.0;  ///< [N], contact flag of a manipulation frame (force norm)
  /// [1/s] bandwidth K of the generalized-momentum observer that estimates the external joint torques of the arm
  /// (the manipulation force, docs/estimator.md); 0: quasi-static J^T f = g - tau (no arm dynamics).
  double manipulation_observer_gain = 0.0;
};

/// One IMU sample (alma::msg::Imu): R_IB, omega in B, specific force in B.
struct ImuSample {
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d linear_acceleration = Eigen::Vector3d(0, 0, 9.81);
  bool orientation_valid = true;
};

/// One JointState sample, notation order.
struct JointSample {
  JointVector q = JointVector::Zero(), qd = JointVector::Zero(), tau = JointVector::Zero();
};

enum class ManipulationFrameKind {
  kArm,  ///< on the arm chain: the force that alone explains the arm's external torque
  kFoot  ///< a foot: its leg's force, EstimatedState::contact_force
};

/// One manipulation frame's contact, all in I. `force` is the force ON THE ROBOT (the environment's push on the
/// frame), the convention of planner::ContactKinematics (the object receives -force, Q = -J_o^T f, (2.18)).
struct ManipulationContact {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  bool contact = false;  ///< |force| > manipulation_force_threshold
  bool ground_contact = false;  ///< feet: in stance (the filter's contact flag), `force` is mostly the ground's
  /// Arm frames: A = J J^T, b = J tau_ext of which `force` is the minimum-norm solution (ForceEquation); invalid
  /// for feet, whose leg sees all three force components.
  ForceEquation force_equation;
};

struct EstimatedState {
  Eigen::Vector3d base_position = Eigen::Vector3d::Zero();          ///< r_IB
  Eigen::Quaterniond base_orientation = Eigen::Quaterniond::Identity();  ///< R_IB (from the IMU)
  Eigen::Vector3d base_linear_velocity = Eigen::Vector3d::Zero();   ///< v_B in I
  Eigen::Vector3d base_angular_velocity = Eigen::Vector3d::Zero();  ///< omega_B in I
  std::array<Eigen::Vector3d, kNumFeet> foot_position;              ///< filter feet r_IF_i
  std::array<Eigen::Vector3d, kNumFeet> contact_force;              ///< f_i on the robot in I, J^-T (g - tau)
  std::array<bool, kNumFeet> contact{{false, false, false, false}};
  /// First manipulation frame (manipulation_frames[0], or manipulation_frame) in I, as manipulation[0]: position
  /// r_IE, velocity, and the force on the robot; for an arm frame the least squares of J_arm^T f = tau_ext,arm
  /// (g_arm - tau_arm, or the momentum observer's residual; 3 of 6 arm DoFs).
  Eigen::Vector3d manipulation_position = Eigen::Vector3d::Zero();
  Eigen::Vector3d manipulation_velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d manipulation_force = Eigen::Vector3d::Zero();
  bool manipulation_contact = false;  ///< the four manipulation_* fields: the first manipulation frame's entry
  /// Every manipulation frame (EstimatorParameters::manipulation_frames order), entries [0, manipulation_count).
  std::array<ManipulationContact, kMaxManipulationFrames> manipulation{};
  int manipulation_count = 0;
  bool converged = false;
};

class StateEstimator {
 public:
  /// The model must be ALMA C's (18 joints in notation order, floating base, the four foot frames); throws
  /// std::invalid_argument naming the problem otherwise (or a bad parameter).
  StateEstimator(std::shared_ptr<const model::Model> model, const EstimatorParameters& parameters);

  /// One cycle: kinematics with the measured joints and the IMU orientation, contact flags (schedule: `contact`;
  /// kForce: estimated forces), filter update over `dt` (<= 0: the nominal KalmanParameters::dt). No allocation,
  /// no exception; on error the state is unchanged.
  EstimatorStatus Update(const ImuSample& imu, const JointSample& joints, const std::array<bool, kNumFeet>& contact,
                         double dt = 0.0);
  /// Starts over: the next Update() re-initializes the filter from kinematics.
  void Reset();

  const EstimatedState& state() const { return state_; }
  const LinearKalmanFilter& filter() const { return filter_; }
  const EstimatorParameters& parameters() const { return params_; }
  /// The manipulation frames in use (manipulation_frames, or {manipulation_frame}) and their kinds.
  int manipulation_count() const { return manipulation_count_; }
  const std::string& manipulation_frame_name(int k) const { return manipulation_names_[k]; }
  ManipulationFrameKind manipulation_kind(int k) const {
    return manipulation_foot_[k] >= 0 ? ManipulationFrameKind::kFoot : ManipulationFrameKind::kArm;
  }

 private:
  std::shared_ptr<const model::Model> model_;
  EstimatorParameters params_;
  LinearKalmanFilter filter_;
  model::Data<double> data_;
  Eigen::VectorXd q_, v_;
  Eigen::Matrix<double, 6, Eigen::Dynamic> J_;
  // Generalized-momentum observer (manipulation_observer_gain > 0): M(q) of the previous update, the integral
  // p_0 + sum (tau + Mdot v - n + r) dt, the residual r -> tau_ext, and work vectors (all sized at construction).
  Eigen::MatrixXd M_, M_prev_;
  Eigen::VectorXd observer_integral_, observer_residual_, observer_tau_, observer_work_;
  bool observer_started_ = false;
  std::array<int, kNumFeet> frame_;
  int manipulation_count_ = 0;
  std::vector<std::string> manipulation_names_;
  std::array<int, kMaxManipulationFrames> manipulation_frame_{};  ///< model frame index
  std::array<int, kMaxManipulationFrames> manipulation_foot_{};   ///< foot index 0..3, -1: arm frame
  bool has_arm_frame_ = false;  ///< the arm's external torque (and the observer) is needed
  bool has_foot_frame_ = false; ///< a foot is a manipulation frame (its leg's observer rows are used)
  KalmanInput input_;
  EstimatedState state_;
};

}  // namespace alma::estimator
