#pragma once
// The joint driver's control law, limits and modes (pure code, no DDS, no allocation after construction).
//
//   active:   tau = tau_ff + Kp (q* - q) + Kd (qd* - qd)            thesis (2.19)
//   damping:  tau = -kd_damping qd                                    (safe stop)
//   disabled: tau = 0                                                 (actuator off)
// then the limits: |tau| <= tau_max; beyond |qd| > qd_max only braking torque is let through, at least
// -k_v (qd - qd_max sign(qd)) (velocity limit).
//
// Stable PD (optional, `period_s` > 0 and a joint inertia I): a law evaluated every period_s and held in between
// is an explicit damper; it is unstable once kd period_s / I > 2 (ALMA C's wrist roll, I = 0.75e-3 kg m^2,
// goes unstable at 1 kHz from kd = 1.5 N m s/rad, an actuator's own kHz loop does not). The PD part is then
// taken implicitly for the joint alone: with a = period_s / I, the torque that holds over the period is
//   u_pd = [Kp (q* - q - period_s qd) + Kd (qd* - qd)] / (1 + a (Kd + period_s Kp))
// (backward Euler of I qdd = u_pd, the feed-forward left out), the same for the damping mode and the velocity
// limiter's gain. Slow motions see the continuous PD; no gain makes the joint oscillate.
#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace alma::joint_driver {

/// Stable PD factor 1 / (1 + a (kd + period_s kp)), a = period_s / inertia, of a gain pair held over period_s on
/// a joint of that inertia (see "Stable PD" above); 1 when period_s = 0 (the explicit law).
inline double StablePdFactor(double kp, double kd, double period_s, double inertia) {
  return period_s > 0.0 ? 1.0 / (1.0 + (period_s / inertia) * (kd + period_s * kp)) : 1.0;
}

/// Per-joint mode; values equal alma::msg::JOINT_MODE_* of JointCommand.idl.
enum class JointMode : std::uint8_t { kDisabled = 0, kDamping = 1, kActive = 2 };

/// Static configuration of the law for n joints (vectors of size n).
struct JointLawConfig {
  Eigen::VectorXd tau_max;     ///< torque limit (N m), > 0
  Eigen::VectorXd qd_max;      ///< velocity limit (rad/s), > 0
  Eigen::VectorXd kd_damping;  ///< damping-mode gain (N m s / rad), >= 0
  double velocity_limit_gain = 5.0;  ///< k_v (N m s / rad) of the velocity limiter
  /// Stable PD: the period the law is held for (s, 0: the plain explicit law) and each joint's effective inertia
  /// (kg m^2, > 0; e.g. JointInertiasFromUrdf in limits.hpp). Both set, or period_s = 0.
  double period_s = 0.0;
  Eigen::VectorXd inertia;
  /// Throws std::invalid_argument naming the field if sizes differ or values are out of range.
  void Validate() const;
};

/// One command sample for n joints (layout of JointCommand).
struct JointTarget {
  Eigen::VectorXd q_des, qd_des, tau_ff, kp, kd;  ///< n each
  std::vector<JointMode> mode;                     ///< n
  explicit JointTarget(int n = 0);
  void SetMode(JointMode m);
};

/// Bits of JointState.fault set by the law (others are for the backends).
enum JointFault : std::uint16_t {
  kFaultTorqueLimited = 1u << 0,
  kFaultVelocityLimited = 1u << 1,
  kFaultBadCommand = 1u << 2,  ///< non-finite or negative gain: joint put in damping for this cycle
};

class JointLaw {
 public:
  explicit JointLaw(JointLawConfig config);
  int n() const { return static_cast<int>(config_.tau_max.size()); }
  const JointLawConfig& Config() const { return config_; }

  /// Computes the motor torques tau (n) and per-joint fault bits (n) from the target and the measured q, qd (n).
  /// Real-time safe: no allocation, no exception.
  void Compute(const JointTarget& target, const Eigen::Ref<const Eigen::VectorXd>& q,
               const Eigen::Ref<const Eigen::VectorXd>& qd, Eigen::Ref<Eigen::VectorXd> tau,
               std::uint16_t* faults) const noexcept;

 private:
  JointLawConfig config_;
};

}  // namespace alma::joint_driver
