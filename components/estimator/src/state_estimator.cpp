// StateEstimator: leg kinematics from the model (FK at the IMU orientation, base at the origin), contact
// detection, and the linear Kalman filter.
#include "alma/estimator/state_estimator.hpp"

#include "alma/model/algorithms.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace alma::estimator {

StateEstimator::StateEstimator(std::shared_ptr<const model::Model> model, const EstimatorParameters& parameters)
    : model_(model ? std::move(model) : throw std::invalid_argument("StateEstimator: null model")),
      params_(parameters),
      filter_(parameters.kalman),
      data_(*model_) {
  const model::Model& m = *model_;
  if (!m.floating_base()) throw std::invalid_argument("StateEstimator: model '" + m.name() + "' has a fixed base");
  if (m.nj() != kNumJoints) {
    throw std::invalid_argument("StateEstimator: model '" + m.name() + "' has " + std::to_string(m.nj()) +
                                " joints, expected 18 (docs/notation.md)");
  }
  const auto& order = model::NotationJointOrder();
  for (int i = 0; i < kNumJoints; ++i) {
    if (m.joint_names()[i] != order[i]) {
      throw std::invalid_argument("StateEstimator: model joint " + std::to_string(i) + " is '" + m.joint_names()[i] +
                                  "', expected '" + order[i] + "' (docs/notation.md order)");
    }
  }
  for (int i = 0; i < kNumFeet; ++i) {
    if (!m.HasFrame(params_.foot_frames[i])) {
      throw std::invalid_argument("StateEstimator: parameter foot_frames[" + std::to_string(i) + "]: no frame '" +
                                  params_.foot_frames[i] + "' in model '" + m.name() + "'");
    }
    frame_[i] = m.FrameIndex(params_.foot_frames[i]);
  }
  // Manipulation frames: manipulation_frames, or the single manipulation_frame (older configurations).
  const bool single = params_.manipulation_frames.empty();
  const std::string key = single ? "manipulation_frame" : "manipulation_frames";
  manipulation_names_ = params_.manipulation_frames;
  if (single && !params_.manipulation_frame.empty()) manipulation_names_.push_back(params_.manipulation_frame);
  if (manipulation_names_.size() > static_cast<std::size_t>(kMaxManipulationFrames)) {
    throw std::invalid_argument("estimator parameter '" + key + "': at most " +
                                std::to_string(kMaxManipulationFrames) + " frames, got " +
                                std::to_string(manipulation_names_.size()));
  }
  manipulation_count_ = static_cast<int>(manipulation_names_.size());
  for (int k = 0; k < manipulation_count_; ++k) {
    const std::string& name = manipulation_names_[k];
    for (int l = 0; l < k; ++l) {
      if (manipulation_names_[l] == name) {
        throw std::invalid_argument("estimator parameter '" + key + "': frame '" + name + "' is listed twice");
      }
    }
    if (!m.HasFrame(name)) {
      throw std::invalid_argument("estimator parameter '" + key + "': no frame '" + name + "' in model '" + m.name() +
                                  "'");
    }
    manipulation_frame_[k] = m.FrameIndex(name);
    manipulation_foot_[k] = -1;
    for (int i = 0; i < kNumFeet; ++i) {
      if (params_.foot_frames[i] == name) manipulation_foot_[k] = i;
    }
    if (manipulation_foot_[k] >= 0) {
      has_foot_frame_ = true;
      continue;
    }
    has_arm_frame_ = true;
    // An arm frame is moved by the arm joints 12..17 only (docs/notation.md).
    const auto& chain = m.Support(m.frames()[manipulation_frame_[k]].body);
    bool on_arm = !chain.empty();
    for (int b : chain) {
      const int joint = m.bodies()[b].idx_v - m.nv_base();
      on_arm = on_arm && joint >= 12 && joint < kNumJoints;
    }
    if (!on_arm) {
      throw std::invalid_argument("estimator parameter '" + key + "': frame '" + name +
                                  "' is neither an arm frame (moved only by the arm joints 12..17) nor a foot (" +
                                  params_.foot_frames[0] + ", " + params_.foot_frames[1] + ", " +
                                  params_.foot_frames[2] + ", " + params_.foot_frames[3] + ")");
    }
  }
  if (!(params_.manipulation_force_threshold >= 0.0) || !std::isfinite(params_.manipulation_force_threshold)) {
    throw std::invalid_argument("estimator parameter 'manipulation_force_threshold': expected a finite number >= 0");
  }
  if (!(params_.contact_force_threshold >= 0.0) || !std::isfinite(params_.contact_force_threshold)) {
    throw std::invalid_argument("estimator parameter 'contact_force_threshold': expected a finite number >= 0");
  }
  if (!(params_.contact_full_load_fraction >= 0.0 && params_.contact_full_load_fraction <= 1.0)) {
    throw std::invalid_argument("estimator parameter 'contact_full_load_fraction': expected a number in [0, 1]");
  }
  if (!(params_.foot_radius >= 0.0) || !std::isfinite(params_.foot_radius)) {
    throw std::invalid_argument("estimator parameter 'foot_radius': expected a finite number >= 0");
  }
  if (params_.convergence_updates < 0) {
    throw std::invalid_argument("estimator parameter 'convergence_updates': expected >= 0");
  }
  if (!(params_.convergence_velocity_std > 0.0)) {
    throw std::invalid_argument("estimator parameter 'convergence_velocity_std': expected > 0");
  }
  q_ = m.Neutral();
  v_ = Eigen::VectorXd::Zero(m.nv());
  J_ = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, m.nv());
  if (!(params_.manipulation_observer_gain >= 0.0) || !std::isfinite(params_.manipulation_observer_gain)) {
    throw std::invalid_argument("estimator parameter 'manipulation_observer_gain': expected a finite number >= 0");
  }
  M_ = M_prev_ = Eigen::MatrixXd::Zero(m.nv(), m.nv());
  observer_integral_ = observer_residual_ = observer_tau_ = observer_work_ = Eigen::VectorXd::Zero(m.nv());
  for (int i = 0; i < kNumFeet; ++i) {
    state_.foot_position[i].setZero();
    state_.contact_force[i].setZero();
    input_.foot_relative_position[i].setZero();
    input_.foot_relative_velocity[i].setZero();
  }
}

void StateEstimator::Reset() {
  filter_ = LinearKalmanFilter(params_.kalman);
  state_.converged = false;
  observer_started_ = false;
}

EstimatorStatus StateEstimator::Update(const ImuSample& imu, const JointSample& joints,
                                       const std::array<bool, kNumFeet>& contact, double dt) {
  if (!std::isfinite(dt) || dt > 1.0) return EstimatorStatus::kBadInput;
  if (!imu.orientation.coeffs().allFinite() || !imu.angular_velocity.allFinite() ||
      !imu.linear_acceleration.allFinite() || !joints.q.allFinite() || !joints.qd.allFinite() ||
      !joints.tau.allFinite()) {
    return EstimatorStatus::kBadInput;
  }
  const double norm = imu.orientation.norm();
  if (!imu.orientation_valid || !(norm > 0.5 && norm < 1.5)) return EstimatorStatus::kBadInput;
  const Eigen::Quaterniond quat = imu.orientation.normalized();
  const Eigen::Matrix3d R = quat.toRotationMatrix();
  const Eigen::Vector3d omega_world = R * imu.angular_velocity;

  // Kinematics with the base at the origin: frame positions are R_IB r_BF_i; with v_B = 0 the frame velocities are
  // the relative velocities omega x R r_BF + R J qd.
  q_.segment<3>(0).setZero();
  q_.segment<4>(3) = quat.coeffs();
  q_.segment<kNumJoints>(7) = joints.q;
  v_.segment<3>(0).setZero();
  v_.segment<3>(3) = omega_world;
  v_.segment<kNumJoints>(6) = joints.qd;
  const Eigen::VectorXd& g = model::Gravity(*model_, data_, q_);
  model::ForwardKinematics(*model_, data_, q_, v_);

  input_.rotation = R;
  input_.specific_force = imu.linear_acceleration;
  std::array<Eigen::Vector3d, kNumFeet> force;
  std::array<bool, kNumFeet> flags = contact;
  for (int i = 0; i < kNumFeet; ++i) {
    input_.foot_relative_position[i] = data_.frame_position[frame_[i]];
    const Eigen::Matrix<double, 6, 1> twist = model::FrameVelocity(*model_, data_, frame_[i]);
    input_.foot_relative_velocity[i] = twist.head<3>();
    // omega_F does not depend on v_B (zero here): the foot's world angular velocity.
    input_.foot_rolling_velocity[i] = twist.tail<3>().cross(Eigen::Vector3d(0.0, 0.0, params_.foot_radius));
    // Static foot force on the robot: tau_leg = g_leg - J_leg^T f  =>  f = J_leg^-T (g_leg - tau_leg) (2.3).
    model::FrameJacobian(*model_, data_, frame_[i], J_);
    const Eigen::Matrix3d Jleg = J_.block<3, 3>(0, 6 + 3 * i);
    const Eigen::Vector3d rhs = g.segment<3>(6 + 3 * i) - joints.tau.segment<3>(3 * i);
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(Jleg.transpose());
    force[i] = lu.isInvertible() ? Eigen::Vector3d(lu.solve(rhs)) : Eigen::Vector3d::Zero();
    if (params_.contact_source == ContactSource::kForce) flags[i] = force[i].z() > params_.contact_force_threshold;
  }
  // Load trust: a foot that carries a small share of the weight has little friction to hold it still.
  double total_load = 0.0;
  for (int i = 0; i < kNumFeet; ++i) total_load += std::max(0.0, force[i].z());
  const double full_load = params_.contact_full_load_fraction * total_load;
  for (int i = 0; i < kNumFeet; ++i) {
    input_.load_trust[i] = 1.0;
    if (params_.contact_source == ContactSource::kForce && full_load > params_.contact_force_threshold)
      input_.load_trust[i] = std::clamp((force[i].z() - params_.contact_force_threshold) /
                                            (full_load - params_.contact_force_threshold),
                                        0.0, 1.0);
  }
  input_.contact = flags;

  // External torque of the arm, tau_ext = J_arm^T f of its contact: quasi-static g - tau, or the momentum
  // observer's residual. Shared by every arm frame.
  Eigen::Matrix<double, 6, 1> arm_tau_ext = g.segment<6>(6 + 12) - joints.tau.segment<6>(12);
  const bool observer = (has_arm_frame_ || has_foot_frame_) && params_.manipulation_observer_gain > 0.0 && dt > 0.0;
  if (observer) {
    // Generalized-momentum observer (De Luca et al.): p = M(q) v, pdot = tau + tau_ext + Mdot v - n(q, v) with
    // n = C v + g, so r = K (p - p_0 - sum (tau + Mdot v - n + r) dt) follows tau_ext with bandwidth K and
    // needs no accelerations: the arm's own accelerations are not read as a contact force. The base velocity is
    // the filter's (previous update); the base rows of r carry the foot forces and are not used.
    v_.segment<3>(0) = filter_.initialized() ? filter_.base_velocity() : Eigen::Vector3d::Zero();
    M_ = model::Crba(*model_, data_, q_);
    const Eigen::VectorXd& n = model::NonlinearEffects(*model_, data_, q_, v_);
    observer_tau_.setZero();
    observer_tau_.tail<kNumJoints>() = joints.tau;
    if (!observer_started_) {
      observer_integral_.noalias() = M_ * v_;
      observer_residual_.setZero();
      M_prev_ = M_;
      observer_started_ = true;
    }
    observer_work_.noalias() = (M_ - M_prev_) * v_;  // Mdot v dt
    observer_integral_ += observer_work_;
    observer_integral_ += (observer_tau_ - n + observer_residual_) * dt;
    observer_residual_.noalias() = M_ * v_;
    observer_residual_ -= observer_integral_;
    observer_residual_ *= params_.manipulation_observer_gain;
    M_prev_ = M_;
    arm_tau_ext = observer_residual_.segment<6>(6 + 12);  // tau_ext of the arm = J_arm^T f
    v_.segment<3>(0).setZero();
    model::ForwardKinematics(*model_, data_, q_, v_);  // restore the relative kinematics (Crba/nle overwrote them)
  }

  // Manipulation frames: relative kinematics now, world position/velocity after the filter update. Every force is
  // the force on the robot in I (planner::ContactKinematics); its generalized force is J^T f (2.18).
  std::array<Eigen::Vector3d, kMaxManipulationFrames> manip_rel, manip_rel_vel, manip_force;
  std::array<ForceEquation, kMaxManipulationFrames> manip_equation{};
  for (int k = 0; k < manipulation_count_; ++k) {
    const int foot = manipulation_foot_[k];
    if (foot >= 0) {
      manip_rel[k] = input_.foot_relative_position[foot];
      manip_rel_vel[k] = input_.foot_relative_velocity[foot];
      manip_force[k] = force[foot];  // static: f_i = J_leg^-T (g_leg - tau_leg) (above)
      if (observer) {
        // A lifted foot that pushes swings its leg: the static estimate reads the leg's accelerations as force.
        // The observer's leg rows are tau_ext of that leg alone, J_leg^T f_i (only its own contact moves them).
        model::FrameJacobian(*model_, data_, frame_[foot], J_);
        const Eigen::FullPivLU<Eigen::Matrix3d> lu(J_.block<3, 3>(0, 6 + 3 * foot).transpose());
        if (lu.isInvertible()) manip_force[k] = lu.solve(Eigen::Vector3d(observer_residual_.segment<3>(6 + 3 * foot)));
      }
      continue;
    }
    const int frame = manipulation_frame_[k];
    manip_rel[k] = data_.frame_position[frame];
    manip_rel_vel[k] = model::FrameVelocity(*model_, data_, frame).head<3>();
    model::FrameJacobian(*model_, data_, frame, J_);
    // The force that alone explains the arm's external torque: least squares of J_arm^T f = tau_ext (2.3),
    // f = (J J^T + eps I)^-1 J tau_ext, lightly damped (a frame before the wrist has zero columns, e.g. ARM_ELBOW).
    const Eigen::Matrix<double, 3, 6> Ja = J_.block<3, 6>(0, 6 + 12);  // arm joints 12..17
    const Eigen::Matrix3d JJt = Ja * Ja.transpose() + 1e-9 * Eigen::Matrix3d::Identity();
    manip_force[k] = JJt.ldlt().solve(Ja * arm_tau_ext);
    manip_equation[k].J = Ja;
    manip_equation[k].tau = arm_tau_ext;
    manip_equation[k].valid = true;
  }

  EstimatorStatus status;
  if (!filter_.initialized()) {
    status = filter_.InitializeFromKinematics(input_, params_.initial_base_x, params_.initial_base_y);
  } else {
    status = filter_.Update(input_, dt > 0.0 ? dt : params_.kalman.dt);
  }
  if (status != EstimatorStatus::kOk) return status;

  state_.base_position = filter_.base_position();
  state_.base_linear_velocity = filter_.base_velocity();
  state_.base_orientation = quat;
  state_.base_angular_velocity = omega_world;
  for (int i = 0; i < kNumFeet; ++i) {
    state_.foot_position[i] = filter_.foot_position(i);
    state_.contact_force[i] = force[i];
  }
  state_.contact = flags;
  state_.manipulation_count = manipulation_count_;
  for (int k = 0; k < manipulation_count_; ++k) {
    ManipulationContact& c = state_.manipulation[k];
    c.position = state_.base_position + manip_rel[k];
    c.velocity = state_.base_linear_velocity + manip_rel_vel[k];
    c.force = manip_force[k];
    c.force_equation = manip_equation[k];
    c.contact = manip_force[k].norm() > params_.manipulation_force_threshold;
    c.ground_contact = manipulation_foot_[k] >= 0 && flags[manipulation_foot_[k]];
  }
  if (manipulation_count_ > 0) {
    const ManipulationContact& first = state_.manipulation[0];
    state_.manipulation_position = first.position;
    state_.manipulation_velocity = first.velocity;
    state_.manipulation_force = first.force;
    state_.manipulation_contact = first.contact;
  } else {
    state_.manipulation_position = state_.base_position;
    state_.manipulation_velocity = state_.base_linear_velocity;
    state_.manipulation_force.setZero();
    state_.manipulation_contact = false;
  }
  const double vel_std = std::sqrt(filter_.covariance().diagonal().segment<3>(3).maxCoeff());
  state_.converged = filter_.updates() >= static_cast<std::uint64_t>(params_.convergence_updates) &&
                     vel_std < params_.convergence_velocity_std;
  return EstimatorStatus::kOk;
}

}  // namespace alma::estimator
