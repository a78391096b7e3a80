#pragma once
// Scalar penalty functions that turn an inequality h >= 0 into a cost term (value, first and second
// derivative with respect to h). Used by the SLQ solver for the inequalities of (2.1), e.g. the friction
// cone (2.9), the joint limits (2.10) and the relaxed complementarity (2.11).
#include <cmath>

namespace alma::ocp {

/// Value and derivatives of a scalar penalty p(h).
struct PenaltyValue {
  double value = 0.0, d1 = 0.0, d2 = 0.0;
};

/// Relaxed log barrier (Hauser/Saccon, Feller/Ebenbauer): mu * B(h) with
///   B(h) = -ln(h)                                   for h > delta
///   B(h) = 0.5 * (((h - 2 delta) / delta)^2 - 1) - ln(delta)   for h <= delta
/// C2 at h = delta, defined for infeasible h (so infeasible rollouts have a finite merit). d2 > 0 always.
inline PenaltyValue RelaxedBarrier(double h, double mu, double delta) {
  PenaltyValue p;
  if (h > delta) {
    p.value = -mu * std::log(h);
    p.d1 = -mu / h;
    p.d2 = mu / (h * h);
  } else {
    const double z = (h - 2.0 * delta) / delta;
    p.value = mu * (0.5 * (z * z - 1.0) - std::log(delta));
    p.d1 = mu * z / delta;
    p.d2 = mu / (delta * delta);
  }
  return p;
}

/// Powell-Hestenes-Rockafellar augmented Lagrangian term for h >= 0 with multiplier lambda >= 0 and
/// penalty rho > 0:  (max(0, lambda - rho h)^2 - lambda^2) / (2 rho).
/// Its minimiser over the outer iterations satisfies the KKT conditions with multiplier
/// lambda+ = max(0, lambda - rho h) (see AugmentedLagrangianUpdate).
inline PenaltyValue AugmentedLagrangian(double h, double lambda, double rho) {
  PenaltyValue p;
  const double t = lambda - rho * h;
  if (t > 0.0) {
    p.value = (t * t - lambda * lambda) / (2.0 * rho);
    p.d1 = -t;
    p.d2 = rho;
  } else {
    p.value = -lambda * lambda / (2.0 * rho);
  }
  return p;
}

/// First-order multiplier update of the PHR method: lambda+ = max(0, lambda - rho h).
inline double AugmentedLagrangianUpdate(double h, double lambda, double rho) {
  const double t = lambda - rho * h;
  return t > 0.0 ? t : 0.0;
}

}  // namespace alma::ocp
