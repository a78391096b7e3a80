#pragma once
// Exact first derivatives of inverse dynamics by forward-mode AD (AdScalar), for the WBC, the estimator and
// planner terms that need the full dynamics: tau = RNEA(q, v, a) = M(q) a + b(q, v) (nv).
#include "alma/model/autodiff.hpp"
#include "alma/model/data.hpp"

namespace alma::model {

/// d tau / dq (tangent dq, see Integrate), d tau / dv (nv x nv each); d tau / da = M(q). Allocation-free after
/// construction; up to 64 directions per AD pass (nv <= 64).
class RneaDerivatives {
 public:
  explicit RneaDerivatives(const Model& model);
  /// Fills dtau_dq and dtau_dv (nv x nv) and tau (nv).
  void Compute(const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Eigen::VectorXd& a);
  Eigen::MatrixXd dtau_dq;
  Eigen::MatrixXd dtau_dv;
  Eigen::VectorXd tau;

 private:
  const Model* model_;
  Data<AdScalar> data_;
  VectorX<AdScalar> q0_, dq_, q_, v_, a_;
};

}  // namespace alma::model
