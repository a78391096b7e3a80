#pragma once
/// Linear Kalman filter for the floating base of a legged robot (MIT Cheetah / legged_control style), DDS-free.
///
/// State (18): x = [r_IB (3), v_B (3), r_IF_1 .. r_IF_4 (12)], all in the world frame I (docs/notation.md).
/// Process (discrete, dt):   r_IB+ = r_IB + dt v_B + dt^2/2 a,  v_B+ = v_B + dt a,  r_IF_i+ = r_IF_i,
///   with a = R_IB a_m + g the IMU specific force rotated to I plus gravity (the base acceleration, (2.3)).
/// Measurements (28): for every foot i
///   r_IF_i - r_IB = R_IB r_BF_i(q_j)                     (leg kinematics, 3)
///   v_B           = -(omega_B x R_IB r_BF_i + R_IB J_i qd_j) + u_i  (the stance foot does not move, or rolls
///                   with the known velocity u_i = omega_F x rho e_z of its sphere centre, 3)
///   e_z^T r_IF_i  = ground height of the foot frame      (flat ground, 1)
/// Contact trust: foot i has a trust t_i in [0, 1] (0 in swing, ramping to 1 over `contact_ramp_time` after
/// touch-down); its process noise and its velocity/height measurement noises are scaled by
/// 1 + (1 - t_i) * swing_noise_scale, so a swing foot follows the kinematics and does not move the base.
/// Fixed-size matrices, no allocation after construction, no exceptions in Update() (status codes).
#include <Eigen/Core>

#include <array>
#include <cstdint>

namespace alma::estimator {

/// Result of an estimator call; kOk is 0.
enum class EstimatorStatus : int {
  kOk = 0,
  kBadInput = 1,         ///< a non-finite or out-of-range input; the state is unchanged
  kNotInitialized = 2,   ///< Update() before Initialize()
  kNumericalFailure = 3  ///< the innovation covariance was not positive definite; the state is unchanged
};
const char* ToString(EstimatorStatus status);

/// Noise settings (standard deviations) and timing. Values are SI; noises are per sqrt(s) for the process
/// (continuous white noise, Q = sigma^2 dt) and absolute for the measurements (R = sigma^2).
struct KalmanParameters {
  double dt = 0.0025;                       ///< filter period [s] (400 Hz)
  double process_position_noise = 0.02;     ///< base position random walk [m / sqrt(s)]
  double process_velocity_noise = 0.2;      ///< IMU acceleration noise [m / s / sqrt(s)]
  double process_foot_noise = 0.01;         ///< stance-foot slip [m / sqrt(s)]
  double measurement_foot_position_noise = 0.002;  ///< leg kinematics [m]
  double measurement_foot_velocity_noise = 0.05;   ///< leg kinematic velocity [m/s]
  double measurement_foot_height_noise = 0.005;    ///< ground height of a stance foot [m]
  double swing_noise_scale = 1e4;           ///< noise scale of a foot not in contact (variance factor 1 + scale)
  double contact_ramp_time = 0.01;          ///< trust ramp after touch-down [s]
  /// Chi-square gate on a stance foot's velocity innovation (3 dof; 0: off; default chi^2_3 at 0.99). A foot whose
  /// kinematic base velocity disagrees with the prediction by d^2 > gate (a slipping or bouncing foot) has its
  /// velocity variance scaled by d^2 / gate and its position held with trust gate / d^2 for that update.
  double velocity_outlier_gate = 11.34;
  double ground_height = 0.0;               ///< height of the foot frame on the ground (foot radius) [m]
  double initial_position_std = 0.01;       ///< initial covariance of base and feet positions [m]
  double initial_velocity_std = 0.1;        ///< initial covariance of the base velocity [m/s]
};

/// Per-cycle input of the filter (kinematics already evaluated by the caller, see StateEstimator).
struct KalmanInput {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();   ///< R_IB from the IMU
  Eigen::Vector3d specific_force = Eigen::Vector3d(0, 0, 9.81);  ///< a_m in B (includes -g) [m/s^2]
  std::array<Eigen::Vector3d, 4> foot_relative_position;    ///< R_IB r_BF_i, in I [m]
  std::array<Eigen::Vector3d, 4> foot_relative_velocity;    ///< d/dt (r_IF_i - r_IB) with the feet fixed, in I
  /// Velocity of a rolling foot frame (sphere centre) in stance, omega_F x (rho e_z), in I (zero: point feet).
  /// Stance feet move by dt times it in the prediction, and the stance velocity measurement becomes
  /// v_B = rolling - relative velocity.
  std::array<Eigen::Vector3d, 4> foot_rolling_velocity{
      {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}};
  std::array<bool, 4> contact{{true, true, true, true}};    ///< LF RF LH RH
  /// Trust of a stance foot from its normal load, in [0, 1] (1: fully loaded; StateEstimator's
  /// contact_full_load_fraction). It multiplies the touch-down ramp: a foot that carries little of the robot's weight has
  /// little friction to hold it (a lifting foot drags, a touching-down one bounces) and hardly moves the base.
  std::array<double, 4> load_trust{{1.0, 1.0, 1.0, 1.0}};
};

class LinearKalmanFilter {
 public:
  static constexpr int kStates = 18;
  static constexpr int kMeasurements = 28;
  using StateVector = Eigen::Matrix<double, kStates, 1>;
  using StateMatrix = Eigen::Matrix<double, kStates, kStates>;
  using MeasurementVector = Eigen::Matrix<double, kMeasurements, 1>;
  using MeasurementMatrix = Eigen::Matrix<double, kMeasurements, kStates>;
  using InnovationMatrix = Eigen::Matrix<double, kMeasurements, kMeasurements>;

  /// Throws std::invalid_argument naming the parameter when a value is not finite or out of range.
  explicit LinearKalmanFilter(const KalmanParameters& parameters);

  /// Sets the state (base position/velocity in I, feet in I) and the initial covariance; all feet trusted.
  void Initialize(const Eigen::Vector3d& base_position, const Eigen::Vector3d& base_velocity,
                  const std::array<Eigen::Vector3d, 4>& feet);
  /// Initializes from kinematics: base height from the mean of the stance feet's heights, base x/y given.
  EstimatorStatus InitializeFromKinematics(const KalmanInput& input, double base_x = 0.0, double base_y = 0.0);
  /// One predict + correct cycle over the nominal dt. No allocation; on an error status the state and covariance
  /// are unchanged.
  EstimatorStatus Update(const KalmanInput& input) { return Update(input, params_.dt); }
  /// The same over `dt` seconds (e.g. the time between two IMU stamps); dt must be in (0, 1] (else kBadInput).
  EstimatorStatus Update(const KalmanInput& input, double dt);

  bool initialized() const { return initialized_; }
  const StateVector& state() const { return x_; }
  const StateMatrix& covariance() const { return P_; }
  Eigen::Vector3d base_position() const { return x_.segment<3>(0); }
  Eigen::Vector3d base_velocity() const { return x_.segment<3>(3); }
  Eigen::Vector3d foot_position(int i) const { return x_.segment<3>(6 + 3 * i); }
  double contact_trust(int i) const { return trust_[i]; }
  const KalmanParameters& parameters() const { return params_; }
  std::uint64_t updates() const { return updates_; }

 private:
  KalmanParameters params_;
  bool initialized_ = false;
  std::uint64_t updates_ = 0;
  std::array<double, 4> trust_{{1, 1, 1, 1}};
  StateVector x_, x_pred_;
  StateMatrix P_, P_pred_, A_, Q_;
  Eigen::Matrix<double, kStates, 3> B_;
  MeasurementMatrix C_;
  MeasurementVector y_, innovation_, r_diag_;
  InnovationMatrix S_;
  Eigen::Matrix<double, kStates, kMeasurements> PCt_, K_;
  Eigen::Matrix<double, kMeasurements, kStates> SinvCP_;
};

}  // namespace alma::estimator
