// Linear Kalman filter and StateEstimator on synthetic data: standing, constant base velocity, noise, a swing
// foot, bad input, no allocation in Update().
#include "alma/testing/allocation_counter.hpp"
#include "alma/estimator/kalman_filter.hpp"
#include "alma/estimator/state_estimator.hpp"
#include "alma/model/algorithms.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <memory>
#include <random>

namespace alma::estimator {
namespace {

using Eigen::Vector3d;

constexpr double kG = 9.81;

Eigen::Matrix3d TestRotation() {
  return (Eigen::AngleAxisd(0.3, Vector3d::UnitZ()) * Eigen::AngleAxisd(0.05, Vector3d::UnitX()) *
          Eigen::AngleAxisd(-0.04, Vector3d::UnitY()))
      .toRotationMatrix();
}

std::array<Vector3d, 4> GroundFeet(double ground) {
  return {{Vector3d(0.35, 0.2, ground), Vector3d(0.35, -0.2, ground), Vector3d(-0.35, 0.2, ground),
           Vector3d(-0.35, -0.2, ground)}};
}

/// Exact measurements for a base at p with velocity v and world acceleration a; feet at `feet` moving with
/// `foot_velocity` (zero for stance feet).
KalmanInput Measure(const Eigen::Matrix3d& R, const Vector3d& p, const Vector3d& v, const Vector3d& a,
                    const std::array<Vector3d, 4>& feet, const std::array<Vector3d, 4>& foot_velocity,
                    const std::array<bool, 4>& contact) {
  KalmanInput in;
  in.rotation = R;
  in.specific_force = R.transpose() * (a - Vector3d(0, 0, -kG));
  for (int i = 0; i < 4; ++i) {
    in.foot_relative_position[i] = feet[i] - p;
    in.foot_relative_velocity[i] = foot_velocity[i] - v;
  }
  in.contact = contact;
  return in;
}

const std::array<Vector3d, 4> kStill{{Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero()}};
const std::array<bool, 4> kAllStance{{true, true, true, true}};

TEST(LinearKalmanFilter, StandingConvergesFromWrongInitialState) {
  KalmanParameters kp;
  kp.ground_height = 0.03;
  LinearKalmanFilter f(kp);
  const Vector3d p(0.1, -0.2, 0.45);
  const auto feet = GroundFeet(kp.ground_height);
  // Wrong initial velocity and height.
  f.Initialize(p + Vector3d(0, 0, 0.05), Vector3d(0.3, -0.2, 0.1), feet);
  const KalmanInput in = Measure(TestRotation(), p, Vector3d::Zero(), Vector3d::Zero(), feet, kStill, kAllStance);
  for (int k = 0; k < 800; ++k) ASSERT_EQ(f.Update(in), EstimatorStatus::kOk);  // 2 s at 400 Hz
  EXPECT_LT(f.base_velocity().norm(), 1e-6);
  EXPECT_NEAR(f.base_position().z(), p.z(), 1e-6);
  for (int i = 0; i < 4; ++i) {
    const Vector3d rel = f.foot_position(i) - f.base_position();
    EXPECT_LT((rel - (feet[i] - p)).norm(), 1e-6) << "foot " << i;
    EXPECT_NEAR(f.foot_position(i).z(), kp.ground_height, 1e-6);
  }
  // The velocity error decays quickly: the covariance is small.
  EXPECT_LT(std::sqrt(f.covariance().diagonal().segment<3>(3).maxCoeff()), 0.05);
}

TEST(LinearKalmanFilter, ConstantVelocityBaseConverges) {
  KalmanParameters kp;
  LinearKalmanFilter f(kp);
  const Eigen::Matrix3d R = TestRotation();
  const auto feet = GroundFeet(0.0);
  const Vector3d v(0.5, 0.1, -0.02);
  Vector3d p(0.0, 0.0, 0.45);
  f.Initialize(p, Vector3d::Zero(), feet);  // starts at rest: velocity error 0.51 m/s
  double max_late_velocity_error = 0.0, max_late_relative_error = 0.0;
  for (int k = 0; k < 1200; ++k) {
    p += kp.dt * v;
    ASSERT_EQ(f.Update(Measure(R, p, v, Vector3d::Zero(), feet, kStill, kAllStance)), EstimatorStatus::kOk);
    if (k >= 800) {
      max_late_velocity_error = std::max(max_late_velocity_error, (f.base_velocity() - v).norm());
      for (int i = 0; i < 4; ++i) {
        max_late_relative_error = std::max(
            max_late_relative_error, ((f.foot_position(i) - f.base_position()) - (feet[i] - p)).norm());
      }
    }
  }
  EXPECT_LT(max_late_velocity_error, 1e-6);
  EXPECT_LT(max_late_relative_error, 1e-6);
  // Absolute position: only the transient of the initial velocity error moves base and feet together.
  EXPECT_LT((f.base_position() - p).norm(), 5e-3);
  EXPECT_NEAR(f.base_position().z(), p.z(), 1e-6);  // height is observable (feet on the ground)
}

TEST(LinearKalmanFilter, JitteredTimeStepsFollowTheDataTime) {
  KalmanParameters kp;
  LinearKalmanFilter f(kp);
  const Eigen::Matrix3d R = TestRotation();
  const auto feet = GroundFeet(0.0);
  const Vector3d v(0.5, -0.2, 0.0), a(0.4, 0.0, 0.0);  // constant acceleration
  Vector3d p(0.0, 0.0, 0.45), vel = v;
  f.Initialize(p, vel, feet);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(0.5e-3, 4e-3);
  for (int k = 0; k < 600; ++k) {
    const double dt = jitter(rng);
    p += dt * vel + 0.5 * dt * dt * a;
    vel += dt * a;
    ASSERT_EQ(f.Update(Measure(R, p, vel, a, feet, kStill, kAllStance), dt), EstimatorStatus::kOk);
  }
  EXPECT_LT((f.base_velocity() - vel).norm(), 1e-6);
  EXPECT_LT((f.base_position() - p).norm(), 1e-6);  // exact model and measurements: no drift
  EXPECT_EQ(f.Update(Measure(R, p, vel, a, feet, kStill, kAllStance), 0.0), EstimatorStatus::kBadInput);
}

/// Base rocking in x while the spherical feet roll (centres move with u = omega_F x rho e_z); returns the largest
/// velocity error after 0.5 s with or without the rolling input.
double RollingRun(bool use_rolling) {
  KalmanParameters kp;
  LinearKalmanFilter f(kp);
  auto feet = GroundFeet(0.03);
  Vector3d p(0.0, 0.0, 0.5), v(0.0, 0.0, 0.0);
  f.Initialize(p, v, feet);
  double max_err = 0.0;
  for (int k = 0; k < 800; ++k) {
    const double t = k * kp.dt, w = 2.0 * M_PI * 1.5;
    const Vector3d a(-0.02 * w * w * std::sin(w * t), 0.0, 0.0);  // x = 0.02 sin(w t)
    v = Vector3d(0.02 * w * std::cos(w * t), 0.0, 0.0);
    p = Vector3d(0.02 * std::sin(w * t), 0.0, 0.5);
    // Feet roll about y (omega_F = 0.5 v_x / rho): centre velocity u = omega_F x rho e_z.
    const Vector3d omega_f(0.0, 0.5 * v.x() / 0.03, 0.0);
    const Vector3d u = omega_f.cross(Vector3d(0, 0, 0.03));
    std::array<Vector3d, 4> fv;
    for (int i = 0; i < 4; ++i) {
      feet[i] += kp.dt * u;
      fv[i] = u;
    }
    KalmanInput in = Measure(Eigen::Matrix3d::Identity(), p, v, a, feet, fv, kAllStance);
    if (use_rolling) in.foot_rolling_velocity = fv;
    if (f.Update(in) != EstimatorStatus::kOk) return std::numeric_limits<double>::infinity();
    if (k >= 200) max_err = std::max(max_err, (f.base_velocity() - v).norm());
  }
  return max_err;
}

TEST(LinearKalmanFilter, RollingFeetCorrection) {
  const double with = RollingRun(true), without = RollingRun(false);
  EXPECT_LT(with, 1e-3);
  EXPECT_GT(without, 10.0 * with);  // the static-foot assumption is visibly wrong for rolling feet
}

TEST(LinearKalmanFilter, NoiseIsFiltered) {
  KalmanParameters kp;
  LinearKalmanFilter f(kp);
  const Eigen::Matrix3d R = TestRotation();
  const auto feet = GroundFeet(0.0);
  const Vector3d v(0.3, 0.0, 0.0);
  Vector3d p(0.0, 0.0, 0.45);
  f.Initialize(p, v, feet);
  std::mt19937 rng(42);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto noise = [&](double s) { return Vector3d(s * n01(rng), s * n01(rng), s * n01(rng)); };
  const double acc_sigma = 0.2, pos_sigma = 0.002, vel_sigma = 0.05;
  double sq_velocity = 0.0, sq_raw_velocity = 0.0, sq_height = 0.0;
  int samples = 0;
  for (int k = 0; k < 2000; ++k) {
    p += kp.dt * v;
    KalmanInput in = Measure(R, p, v, Vector3d::Zero(), feet, kStill, kAllStance);
    in.specific_force += noise(acc_sigma);
    for (int i = 0; i < 4; ++i) {
      in.foot_relative_position[i] += noise(pos_sigma);
      in.foot_relative_velocity[i] += noise(vel_sigma);
    }
    ASSERT_EQ(f.Update(in), EstimatorStatus::kOk);
    if (k >= 400) {
      sq_velocity += (f.base_velocity() - v).squaredNorm();
      // Best instantaneous kinematic estimate: the mean of the four stance feet's velocity measurements.
      Vector3d mean = Vector3d::Zero();
      for (int i = 0; i < 4; ++i) mean -= 0.25 * in.foot_relative_velocity[i];
      sq_raw_velocity += (mean - v).squaredNorm();
      sq_height += std::pow(f.base_position().z() - p.z(), 2);
      ++samples;
    }
  }
  const double rms_velocity = std::sqrt(sq_velocity / samples);
  const double rms_raw = std::sqrt(sq_raw_velocity / samples);
  const double rms_height = std::sqrt(sq_height / samples);
  EXPECT_NEAR(rms_raw, std::sqrt(3.0) * vel_sigma / 2.0, 0.005);  // mean of 4 feet: sigma sqrt(3) / 2
  EXPECT_LT(rms_velocity, 0.5 * rms_raw);  // the filter (IMU + kinematics) halves it at least
  EXPECT_LT(rms_height, pos_sigma);
}

/// A filter started on a base 0.45 m up moving at 0.4 m/s over four ground feet (the swing and slip runs).
struct MovingBase {
  explicit MovingBase(const KalmanParameters& parameters) : kp(parameters), f(parameters) { f.Initialize(p, v, feet); }
  KalmanParameters kp;
  LinearKalmanFilter f;
  const Eigen::Matrix3d R = TestRotation();
  std::array<Vector3d, 4> feet = GroundFeet(0.0);
  const Vector3d v{0.4, 0.0, 0.0};
  Vector3d p{0.0, 0.0, 0.45};
};

/// LF swings (lifted 8 cm, moving forward 20 cm in 0.3 s) while the base moves at constant velocity; returns the
/// largest base velocity error during the swing and the largest error of the swing foot's estimate.
std::pair<double, double> SwingRun(bool flag_swing_foot) {
  MovingBase base{KalmanParameters{}};
  auto& [kp, f, R, feet, v, p] = base;
  const Vector3d start = feet[0];
  const double T = 0.3;
  double max_v_err = 0.0, max_foot_err = 0.0;
  for (int k = 0; k < 400; ++k) {
    const double t = (k + 1) * kp.dt - 0.2;  // swing during [0, T] after 0.2 s stance
    p += kp.dt * v;
    std::array<Vector3d, 4> foot_velocity = kStill;
    std::array<bool, 4> contact = kAllStance;
    if (t > 0.0 && t < T) {
      const double s = t / T;
      feet[0] = start + Vector3d(0.2 * (s - std::sin(2 * M_PI * s) / (2 * M_PI)), 0.0,
                                 0.08 * 0.5 * (1 - std::cos(2 * M_PI * s)));
      foot_velocity[0] = Vector3d(0.2 / T * (1 - std::cos(2 * M_PI * s)), 0.0, 0.08 * M_PI / T * std::sin(2 * M_PI * s));
      contact[0] = !flag_swing_foot;
    } else if (t >= T) {
      feet[0] = start + Vector3d(0.2, 0, 0);
    }
    if (f.Update(Measure(R, p, v, Vector3d::Zero(), feet, foot_velocity, contact)) != EstimatorStatus::kOk) {
      return {std::numeric_limits<double>::infinity(), 0.0};
    }
    max_v_err = std::max(max_v_err, (f.base_velocity() - v).norm());
    max_foot_err = std::max(max_foot_err, ((f.foot_position(0) - f.base_position()) - (feet[0] - p)).norm());
  }
  return {max_v_err, max_foot_err};
}

TEST(LinearKalmanFilter, SwingFootDoesNotCorruptTheEstimate) {
  const auto [v_err, foot_err] = SwingRun(true);
  EXPECT_LT(v_err, 2e-3);     // base velocity unaffected by the swinging foot
  EXPECT_LT(foot_err, 1e-3);  // the swing foot follows the kinematics
  // Control: the same foot wrongly trusted as stance corrupts the velocity estimate.
  const auto [v_err_trusted, foot_err_trusted] = SwingRun(false);
  EXPECT_GT(v_err_trusted, 10.0 * v_err);
  (void)foot_err_trusted;
}

TEST(LinearKalmanFilter, TouchDownRampsTheTrust) {
  KalmanParameters kp;
  kp.contact_ramp_time = 0.01;  // 4 cycles at 400 Hz
  LinearKalmanFilter f(kp);
  const auto feet = GroundFeet(0.0);
  const Vector3d p(0, 0, 0.45);
  f.Initialize(p, Vector3d::Zero(), feet);
  std::array<bool, 4> contact = kAllStance;
  contact[2] = false;
  ASSERT_EQ(f.Update(Measure(Eigen::Matrix3d::Identity(), p, Vector3d::Zero(), Vector3d::Zero(), feet, kStill, contact)),
            EstimatorStatus::kOk);
  EXPECT_EQ(f.contact_trust(2), 0.0);
  EXPECT_EQ(f.contact_trust(0), 1.0);
  const KalmanInput in = Measure(Eigen::Matrix3d::Identity(), p, Vector3d::Zero(), Vector3d::Zero(), feet, kStill, kAllStance);
  ASSERT_EQ(f.Update(in), EstimatorStatus::kOk);
  EXPECT_NEAR(f.contact_trust(2), 0.25, 1e-12);
  ASSERT_EQ(f.Update(in), EstimatorStatus::kOk);
  EXPECT_NEAR(f.contact_trust(2), 0.5, 1e-12);
  for (int k = 0; k < 3; ++k) ASSERT_EQ(f.Update(in), EstimatorStatus::kOk);
  EXPECT_EQ(f.contact_trust(2), 1.0);
}

/// The base moves at 0.4 m/s on four stance feet; RF, still flagged in contact, slides forward at 0.5 m/s for
/// 40 ms (a lifting foot dragged over the ground, a touch-down that skids). Returns the largest base velocity
/// error and the base position error at the end.
std::pair<double, double> SlipRun(double gate, double rf_load_trust) {
  KalmanParameters parameters;
  parameters.velocity_outlier_gate = gate;
  MovingBase base{parameters};
  auto& [kp, f, R, feet, v, p] = base;
  double max_v_err = 0.0;
  for (int k = 0; k < 200; ++k) {
    const double t = (k + 1) * kp.dt;
    p += kp.dt * v;
    std::array<Vector3d, 4> foot_velocity = kStill;
    if (t > 0.2 && t <= 0.24) {
      foot_velocity[1] = Vector3d(0.5, 0.0, 0.0);
      feet[1] += kp.dt * foot_velocity[1];
    }
    KalmanInput in = Measure(R, p, v, Vector3d::Zero(), feet, foot_velocity, kAllStance);
    in.load_trust[1] = rf_load_trust;
    if (f.Update(in) != EstimatorStatus::kOk) return {std::numeric_limits<double>::infinity(), 0.0};
    max_v_err = std::max(max_v_err, (f.base_velocity() - v).norm());
  }
  return {max_v_err, (f.base_position() - p).norm()};
}

TEST(LinearKalmanFilter, SlippingStanceFootIsGatedOut) {
  const auto [v_ungated, p_ungated] = SlipRun(0.0, 1.0);
  const auto [v_gated, p_gated] = SlipRun(KalmanParameters{}.velocity_outlier_gate, 1.0);
  EXPECT_GT(v_ungated, 0.05);  // one of four trusted feet sliding drags the estimate
  EXPECT_LT(v_gated, 0.3 * v_ungated);
  EXPECT_LT(p_gated, 0.5 * p_ungated);
}

TEST(LinearKalmanFilter, LightlyLoadedFootHardlyMovesTheBase) {
  const auto [v_full, p_full] = SlipRun(0.0, 1.0);
  const auto [v_light, p_light] = SlipRun(0.0, 0.1);  // the estimator's load trust of a lifting foot
  EXPECT_LT(v_light, 0.1 * v_full);
  EXPECT_LT(p_light, 0.1 * p_full);
  // Out-of-range trust is clamped, a non-finite one is bad input.
  const auto [v_over, p_over] = SlipRun(0.0, 7.0);
  EXPECT_NEAR(v_over, v_full, 1e-12);
  (void)p_over;
}

TEST(LinearKalmanFilter, BadInputLeavesTheStateUnchanged) {
  LinearKalmanFilter f{KalmanParameters{}};
  const auto feet = GroundFeet(0.0);
  const Vector3d p(0, 0, 0.45);
  KalmanInput in = Measure(TestRotation(), p, Vector3d::Zero(), Vector3d::Zero(), feet, kStill, kAllStance);
  EXPECT_EQ(f.Update(in), EstimatorStatus::kNotInitialized);
  f.Initialize(p, Vector3d(0.1, 0, 0), feet);
  ASSERT_EQ(f.Update(in), EstimatorStatus::kOk);
  const auto x = f.state();
  const auto P = f.covariance();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  KalmanInput bad = in;
  bad.specific_force.x() = nan;
  EXPECT_EQ(f.Update(bad), EstimatorStatus::kBadInput);
  bad = in;
  bad.foot_relative_position[3].z() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(f.Update(bad), EstimatorStatus::kBadInput);
  bad = in;
  bad.foot_relative_velocity[1].y() = nan;
  EXPECT_EQ(f.Update(bad), EstimatorStatus::kBadInput);
  bad = in;
  bad.rotation(0, 0) = nan;
  EXPECT_EQ(f.Update(bad), EstimatorStatus::kBadInput);
  bad = in;
  bad.load_trust[2] = nan;
  EXPECT_EQ(f.Update(bad), EstimatorStatus::kBadInput);
  bad = in;
  bad.rotation *= 2.0;  // not a rotation
  EXPECT_EQ(f.Update(bad), EstimatorStatus::kBadInput);
  EXPECT_EQ(f.state(), x);
  EXPECT_EQ(f.covariance(), P);
  EXPECT_EQ(f.updates(), 1u);
  EXPECT_EQ(f.Update(in), EstimatorStatus::kOk);
}

TEST(LinearKalmanFilter, InvalidParametersThrowWithTheirName) {
  KalmanParameters kp;
  kp.measurement_foot_velocity_noise = -1.0;
  try {
    LinearKalmanFilter f(kp);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("measurement_foot_velocity_noise"), std::string::npos) << e.what();
  }
  kp = KalmanParameters{};
  kp.dt = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(LinearKalmanFilter{kp}, std::invalid_argument);
  kp = KalmanParameters{};
  kp.velocity_outlier_gate = -1.0;
  EXPECT_THROW(LinearKalmanFilter{kp}, std::invalid_argument);
}

TEST(LinearKalmanFilter, UpdateDoesNotAllocate) {
  LinearKalmanFilter f{KalmanParameters{}};
  const auto feet = GroundFeet(0.0);
  const Vector3d p(0, 0, 0.45);
  const KalmanInput in = Measure(TestRotation(), p, Vector3d::Zero(), Vector3d::Zero(), feet, kStill, kAllStance);
  f.Initialize(p, Vector3d::Zero(), feet);
  ASSERT_EQ(f.Update(in), EstimatorStatus::kOk);
  alma::testing::StartCountingAllocations();
  for (int k = 0; k < 100; ++k) f.Update(in);
  EXPECT_EQ(alma::testing::StopCountingAllocations(), 0u);
}

// ---- StateEstimator on the ALMA C model -------------------------------------------------------------------------

std::shared_ptr<const model::Model> AlmaC() {
  static const auto m = std::make_shared<const model::Model>(
      model::Model::FromUrdfFile(std::string(ALMA_SOURCE_DIR) + "/config/robot/alma_c.urdf",
                                 model::ModelOptions::AlmaC()));
  return m;
}

JointSample StandingJoints() {
  JointSample j;
  for (int leg = 0; leg < 4; ++leg) {
    const bool front = leg < 2;
    j.q[3 * leg + 1] = front ? 0.6 : -0.6;
    j.q[3 * leg + 2] = front ? -1.2 : 1.2;
  }
  j.q[14] = 2.0;
  j.q[16] = 0.6;
  return j;
}

/// Robot truth: standing at base pose (p, R); returns the IMU sample and the feet's world positions.
struct StandingTruth {
  ImuSample imu;
  JointSample joints;
  std::array<Vector3d, 4> feet;
  Vector3d base;
};

StandingTruth Standing(const Eigen::Quaterniond& quat, double ground_height, const Vector3d& per_foot_force) {
  const auto m = AlmaC();
  StandingTruth t;
  t.joints = StandingJoints();
  model::Data<double> d(*m);
  Eigen::VectorXd q = m->Neutral();
  q.segment<4>(3) = quat.coeffs();
  q.segment<18>(7) = t.joints.q;
  model::ForwardKinematics(*m, d, q);
  const char* names[4] = {"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"};
  double lowest = 1e9;
  for (int i = 0; i < 4; ++i) lowest = std::min(lowest, d.frame_position[m->FrameIndex(names[i])].z());
  t.base = Vector3d(0.2, -0.1, ground_height - lowest);
  q.segment<3>(0) = t.base;
  const Eigen::VectorXd g = model::Gravity(*m, d, q);
  model::ForwardKinematics(*m, d, q);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, m->nv());
  for (int i = 0; i < 4; ++i) {
    const int fi = m->FrameIndex(names[i]);
    t.feet[i] = d.frame_position[fi];
    J.setZero();
    model::FrameJacobian(*m, d, fi, J);
    // tau_leg = g_leg - J_leg^T f for the given foot force f on the robot.
    t.joints.tau.segment<3>(3 * i) = g.segment<3>(6 + 3 * i) - J.block<3, 3>(0, 6 + 3 * i).transpose() * per_foot_force;
  }
  t.imu.orientation = quat;
  t.imu.linear_acceleration = quat.toRotationMatrix().transpose() * Vector3d(0, 0, kG);
  return t;
}

TEST(StateEstimator, StandingRobotFromLegKinematics) {
  EstimatorParameters ep;
  ep.kalman.ground_height = 0.03;
  ep.initial_base_x = 0.2;
  ep.initial_base_y = -0.1;
  StateEstimator est(AlmaC(), ep);
  const Eigen::Quaterniond quat(Eigen::AngleAxisd(0.4, Vector3d::UnitZ()));
  const StandingTruth t = Standing(quat, 0.03, Vector3d(0, 0, 100));
  for (int i = 0; i < 4; ++i) ASSERT_NEAR(t.feet[i].z(), 0.03, 1e-9) << "standing pose not level, foot " << i;
  const Vector3d expected_base = t.base;
  for (int k = 0; k < 400; ++k) ASSERT_EQ(est.Update(t.imu, t.joints, kAllStance), EstimatorStatus::kOk);
  const EstimatedState& s = est.state();
  EXPECT_TRUE(s.converged);
  EXPECT_LT((s.base_position - expected_base).norm(), 1e-6);
  EXPECT_LT(s.base_linear_velocity.norm(), 1e-6);
  EXPECT_LT(s.base_orientation.angularDistance(quat), 1e-12);
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT(((s.foot_position[i] - s.base_position) - (t.feet[i] - t.base)).norm(), 1e-6) << i;
    EXPECT_LT((s.contact_force[i] - Vector3d(0, 0, 100)).norm(), 1e-6) << i;
  }
}

TEST(StateEstimator, ForceContactDetectionAndConvergenceFlag) {
  EstimatorParameters ep;
  ep.contact_source = ContactSource::kForce;
  ep.contact_force_threshold = 20.0;
  ep.convergence_updates = 50;
  StateEstimator est(AlmaC(), ep);
  StandingTruth t = Standing(Eigen::Quaterniond::Identity(), 0.0, Vector3d(0, 0, 120));
  // Unload LH (foot force 5 N): it is detected as swing.
  const StandingTruth light = Standing(Eigen::Quaterniond::Identity(), 0.0, Vector3d(0, 0, 5));
  t.joints.tau.segment<3>(6) = light.joints.tau.segment<3>(6);
  const std::array<bool, 4> ignored{{false, false, false, false}};
  for (int k = 0; k < 49; ++k) {
    ASSERT_EQ(est.Update(t.imu, t.joints, ignored), EstimatorStatus::kOk);
    EXPECT_FALSE(est.state().converged) << k;
  }
  ASSERT_EQ(est.Update(t.imu, t.joints, ignored), EstimatorStatus::kOk);
  ASSERT_EQ(est.Update(t.imu, t.joints, ignored), EstimatorStatus::kOk);
  EXPECT_TRUE(est.state().converged);
  EXPECT_TRUE(est.state().contact[0]);
  EXPECT_TRUE(est.state().contact[1]);
  EXPECT_FALSE(est.state().contact[2]);
  EXPECT_TRUE(est.state().contact[3]);
  EXPECT_NEAR(est.state().contact_force[2].z(), 5.0, 1e-6);
}

TEST(StateEstimator, ManipulationForceFromArmTorques) {
  const auto m = AlmaC();
  EstimatorParameters ep;
  ep.initial_base_x = 0.2;  // the truth's base x/y (Standing())
  ep.initial_base_y = -0.1;
  StateEstimator est(m, ep);
  StandingTruth t = Standing(Eigen::Quaterniond::Identity(), 0.0, Vector3d(0, 0, 100));
  // Arm torques of a static push: tau_arm = g_arm - J_arm^T f (force f on the robot at ARM_EE).
  model::Data<double> d(*m);
  Eigen::VectorXd q = m->Neutral();
  q.segment<3>(0) = t.base;
  q.segment<18>(7) = t.joints.q;
  const Eigen::VectorXd g = model::Gravity(*m, d, q);
  model::ForwardKinematics(*m, d, q);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, m->nv());
  const int ee = m->FrameIndex("ARM_EE");
  model::FrameJacobian(*m, d, ee, J);
  const Vector3d f(-30.0, 5.0, 8.0);
  t.joints.tau.segment<6>(12) = g.segment<6>(18) - J.block<3, 6>(0, 18).transpose() * f;
  for (int k = 0; k < 5; ++k) ASSERT_EQ(est.Update(t.imu, t.joints, kAllStance), EstimatorStatus::kOk);
  EXPECT_LT((est.state().manipulation_force - f).norm(), 1e-6);
  EXPECT_TRUE(est.state().manipulation_contact);
  EXPECT_LT((est.state().manipulation_position - d.frame_position[ee]).norm(), 1e-6);
  t.joints.tau.segment<6>(12) = g.segment<6>(18);  // no push
  ASSERT_EQ(est.Update(t.imu, t.joints, kAllStance), EstimatorStatus::kOk);
  EXPECT_LT(est.state().manipulation_force.norm(), 1e-6);
  EXPECT_FALSE(est.state().manipulation_contact);
}

TEST(StateEstimator, NanJointsReturnBadInputAndKeepTheState) {
  StateEstimator est(AlmaC(), EstimatorParameters{});
  StandingTruth t = Standing(Eigen::Quaterniond::Identity(), 0.0, Vector3d(0, 0, 100));
  for (int k = 0; k < 10; ++k) ASSERT_EQ(est.Update(t.imu, t.joints, kAllStance), EstimatorStatus::kOk);
  const auto x = est.filter().state();
  JointSample bad = t.joints;
  bad.q[4] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(est.Update(t.imu, bad, kAllStance), EstimatorStatus::kBadInput);
  ImuSample bad_imu = t.imu;
  bad_imu.orientation.w() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(est.Update(bad_imu, t.joints, kAllStance), EstimatorStatus::kBadInput);
  bad_imu = t.imu;
  bad_imu.orientation_valid = false;
  EXPECT_EQ(est.Update(bad_imu, t.joints, kAllStance), EstimatorStatus::kBadInput);
  EXPECT_EQ(est.filter().state(), x);
}

// The momentum observer (manipulation_observer_gain) reads the push of a fast-moving arm: the arm swings at 2 Hz
// with no contact (its joint torques from inverse dynamics), where the quasi-static J^T f = g - tau reads the arm's
// own accelerations as tens of newtons; then a 25 N push on ARM_EE is added and found.
TEST(StateEstimator, MomentumObserverSeparatesArmDynamicsFromThePush) {
  const auto m = AlmaC();
  const StandingTruth t = Standing(Eigen::Quaterniond::Identity(), 0.0, Vector3d(0, 0, 100));
  EstimatorParameters observer_params, static_params;
  observer_params.manipulation_observer_gain = 50.0;
  for (auto* ep : {&observer_params, &static_params}) ep->initial_base_x = 0.2, ep->initial_base_y = -0.1;
  StateEstimator observer(m, observer_params), quasi_static(m, static_params);
  model::Data<double> d(*m);
  Eigen::VectorXd q = m->Neutral(), v = Eigen::VectorXd::Zero(m->nv()), a = Eigen::VectorXd::Zero(m->nv());
  q.segment<3>(0) = t.base;
  Eigen::Matrix<double, 6, Eigen::Dynamic> J = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, m->nv());
  const int ee = m->FrameIndex("ARM_EE");
  const double dt = 0.001, w = 2.0 * M_PI * 2.0, amplitude = 0.3;
  const Vector3d push(-25.0, 0.0, 0.0);
  double worst_observer = 0.0, worst_static = 0.0;
  for (int k = 0; k < 1200; ++k) {
    const double time = k * dt;
    JointSample js = t.joints;
    for (int j : {13, 14}) {  // shoulder and elbow flexion swing
      js.q[j] = t.joints.q[j] + amplitude * std::sin(w * time);
      js.qd[j] = amplitude * w * std::cos(w * time);
      a[6 + j] = -amplitude * w * w * std::sin(w * time);
    }
    q.segment<18>(7) = js.q;
    v.segment<18>(6) = js.qd;
    const Eigen::VectorXd tau = model::Rnea(*m, d, q, v, a);
    js.tau.segment<6>(12) = tau.segment<6>(18);
    const bool pushing = k >= 800;
    if (pushing) {
      model::ForwardKinematics(*m, d, q);
      J.setZero();
      model::FrameJacobian(*m, d, ee, J);
      js.tau.segment<6>(12) -= J.block<3, 6>(0, 18).transpose() * push;  // tau_arm + J^T f = ID
    }
    ASSERT_EQ(observer.Update(t.imu, js, kAllStance, dt), EstimatorStatus::kOk);
    ASSERT_EQ(quasi_static.Update(t.imu, js, kAllStance, dt), EstimatorStatus::kOk);
    if (k >= 300 && k < 800) {  // swinging freely, after the observer's start-up
      worst_observer = std::max(worst_observer, observer.state().manipulation_force.norm());
      worst_static = std::max(worst_static, quasi_static.state().manipulation_force.norm());
    }
  }
  EXPECT_GT(worst_static, 10.0) << "the swing should fool the quasi-static estimate";
  EXPECT_LT(worst_observer, 2.0);
  EXPECT_LT((observer.state().manipulation_force - push).norm(), 2.5) << observer.state().manipulation_force.transpose();
}

TEST(StateEstimator, UpdateDoesNotAllocate) {
  for (const double observer_gain : {0.0, 50.0}) {
    EstimatorParameters ep;
    ep.contact_source = ContactSource::kForce;
    ep.manipulation_observer_gain = observer_gain;
    StateEstimator est(AlmaC(), ep);
    const StandingTruth t = Standing(Eigen::Quaterniond::Identity(), 0.0, Vector3d(0, 0, 100));
    ASSERT_EQ(est.Update(t.imu, t.joints, kAllStance, 0.001), EstimatorStatus::kOk);
    ASSERT_EQ(est.Update(t.imu, t.joints, kAllStance, 0.001), EstimatorStatus::kOk);
    alma::testing::StartCountingAllocations();
    for (int k = 0; k < 100; ++k) est.Update(t.imu, t.joints, kAllStance, 0.001);
    EXPECT_EQ(alma::testing::StopCountingAllocations(), 0u) << "observer gain " << observer_gain;
  }
}

TEST(StateEstimator, RejectsAModelWithoutTheFootFrames) {
  EstimatorParameters ep;
  ep.foot_frames[1] = "NO_SUCH_FOOT";
  try {
    StateEstimator est(AlmaC(), ep);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("NO_SUCH_FOOT"), std::string::npos) << e.what();
  }
}

TEST(StateEstimator, RejectsALoadFractionOutsideZeroToOne) {
  EstimatorParameters ep;
  ep.contact_full_load_fraction = 1.5;
  try {
    StateEstimator est(AlmaC(), ep);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("contact_full_load_fraction"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace alma::estimator
