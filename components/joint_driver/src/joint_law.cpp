#include "alma/joint_driver/joint_law.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace alma::joint_driver {

void JointLawConfig::Validate() const {
  const auto n = tau_max.size();
  if (n == 0) throw std::invalid_argument("joint law: tau_max is empty");
  if (qd_max.size() != n) throw std::invalid_argument("joint law: qd_max must have one entry per joint");
  if (kd_damping.size() != n) throw std::invalid_argument("joint law: kd_damping must have one entry per joint");
  for (Eigen::Index j = 0; j < n; ++j) {
    if (!(tau_max[j] > 0.0)) throw std::invalid_argument("joint law: tau_max[" + std::to_string(j) + "] must be > 0");
    if (!(qd_max[j] > 0.0)) throw std::invalid_argument("joint law: qd_max[" + std::to_string(j) + "] must be > 0");
    if (!(kd_damping[j] >= 0.0)) {
      throw std::invalid_argument("joint law: kd_damping[" + std::to_string(j) + "] must be >= 0");
    }
  }
  if (!(velocity_limit_gain >= 0.0)) throw std::invalid_argument("joint law: velocity_limit_gain must be >= 0");
  if (!(period_s >= 0.0 && period_s < 1.0)) throw std::invalid_argument("joint law: period_s must be in [0, 1) s");
  if (period_s > 0.0) {
    if (inertia.size() != n) throw std::invalid_argument("joint law: stable PD needs one inertia per joint");
    for (Eigen::Index j = 0; j < n; ++j)
      if (!(inertia[j] > 0.0) || !std::isfinite(inertia[j]))
        throw std::invalid_argument("joint law: inertia[" + std::to_string(j) + "] must be > 0");
  }
}

JointTarget::JointTarget(int n)
    : q_des(Eigen::VectorXd::Zero(n)),
      qd_des(Eigen::VectorXd::Zero(n)),
      tau_ff(Eigen::VectorXd::Zero(n)),
      kp(Eigen::VectorXd::Zero(n)),
      kd(Eigen::VectorXd::Zero(n)),
      mode(static_cast<size_t>(n), JointMode::kDisabled) {}

void JointTarget::SetMode(JointMode m) { std::fill(mode.begin(), mode.end(), m); }

JointLaw::JointLaw(JointLawConfig config) : config_(std::move(config)) { config_.Validate(); }

void JointLaw::Compute(const JointTarget& t, const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& qd, Eigen::Ref<Eigen::VectorXd> tau,
                       std::uint16_t* faults) const noexcept {
  const int nj = n();
  const double h = config_.period_s;
  for (int j = 0; j < nj; ++j) {
    const double inertia = h > 0.0 ? config_.inertia[j] : 1.0;
    auto implicit = [h, inertia](double kp, double kd) { return StablePdFactor(kp, kd, h, inertia); };
    std::uint16_t f = 0;
    JointMode mode = t.mode[j];
    double u = 0.0;
    if (mode == JointMode::kActive) {
      const bool ok = std::isfinite(t.q_des[j]) && std::isfinite(t.qd_des[j]) && std::isfinite(t.tau_ff[j]) &&
                      std::isfinite(t.kp[j]) && std::isfinite(t.kd[j]) && t.kp[j] >= 0.0 && t.kd[j] >= 0.0;
      if (ok) {
        // (2.19); with the stable PD the position error is the one at the end of the period.
        if (h > 0.0) {
          const double pd = t.kp[j] * (t.q_des[j] - q[j] - h * qd[j]) + t.kd[j] * (t.qd_des[j] - qd[j]);
          u = t.tau_ff[j] + implicit(t.kp[j], t.kd[j]) * pd;
        } else {
          u = t.tau_ff[j] + t.kp[j] * (t.q_des[j] - q[j]) + t.kd[j] * (t.qd_des[j] - qd[j]);
        }
      } else {
        f |= kFaultBadCommand;
        mode = JointMode::kDamping;
      }
    } else if (mode != JointMode::kDamping && mode != JointMode::kDisabled) {
      f |= kFaultBadCommand;
      mode = JointMode::kDamping;
    }
    if (mode == JointMode::kDamping) u = -implicit(0.0, config_.kd_damping[j]) * config_.kd_damping[j] * qd[j];
    if (mode == JointMode::kDisabled) {
      tau[j] = 0.0;
      faults[j] = f;
      continue;
    }
    // Velocity limit: beyond qd_max only braking torque.
    const double vmax = config_.qd_max[j];
    const double kv = implicit(0.0, config_.velocity_limit_gain) * config_.velocity_limit_gain;
    if (qd[j] > vmax) {
      u = std::min(u, -kv * (qd[j] - vmax));
      f |= kFaultVelocityLimited;
    } else if (qd[j] < -vmax) {
      u = std::max(u, -kv * (qd[j] + vmax));
      f |= kFaultVelocityLimited;
    }
    const double tmax = config_.tau_max[j];
    if (u > tmax || u < -tmax) {
      u = std::clamp(u, -tmax, tmax);
      f |= kFaultTorqueLimited;
    }
    tau[j] = u;
    faults[j] = f;
  }
}

}  // namespace alma::joint_driver
