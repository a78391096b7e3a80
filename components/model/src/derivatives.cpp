// RNEA derivatives by forward-mode AD: one pass seeded on the tangent of q, one on v.
#include "alma/model/derivatives.hpp"

#include <stdexcept>

#include "alma/model/algorithms.hpp"

namespace alma::model {

RneaDerivatives::RneaDerivatives(const Model& model)
    : dtau_dq(Eigen::MatrixXd::Zero(model.nv(), model.nv())),
      dtau_dv(Eigen::MatrixXd::Zero(model.nv(), model.nv())),
      tau(Eigen::VectorXd::Zero(model.nv())),
      model_(&model),
      data_(model),
      q0_(model.nq()),
      dq_(model.nv()),
      q_(model.nq()),
      v_(model.nv()),
      a_(model.nv()) {
  if (model.nv() > AdDerivative::MaxRowsAtCompileTime) {
    throw ModelError(model.source() + ": RneaDerivatives supports nv <= 64 (got " + std::to_string(model.nv()) + ")");
  }
}

void RneaDerivatives::Compute(const Eigen::VectorXd& q, const Eigen::VectorXd& v, const Eigen::VectorXd& a) {
  const Model& m = *model_;
  const int nv = m.nv();
  // Pass 1: directions = tangent of q.
  for (int k = 0; k < m.nq(); ++k) q0_[k] = AdScalar(q[k], AdDerivative::Zero(nv));
  for (int k = 0; k < nv; ++k) {
    dq_[k] = AdScalar(0.0, AdDerivative::Unit(nv, k));
    v_[k] = AdScalar(v[k], AdDerivative::Zero(nv));
    a_[k] = AdScalar(a[k], AdDerivative::Zero(nv));
  }
  Integrate(m, q0_, dq_, q_);
  const VectorX<AdScalar>& t1 = Rnea(m, data_, q_, v_, a_);
  for (int r = 0; r < nv; ++r) {
    tau[r] = t1[r].value();
    dtau_dq.row(r) = t1[r].derivatives().transpose();
  }
  // Pass 2: directions = v.
  for (int k = 0; k < m.nq(); ++k) q_[k] = AdScalar(q[k], AdDerivative::Zero(nv));
  for (int k = 0; k < nv; ++k) v_[k] = AdScalar(v[k], AdDerivative::Unit(nv, k));
  const VectorX<AdScalar>& t2 = Rnea(m, data_, q_, v_, a_);
  for (int r = 0; r < nv; ++r) dtau_dv.row(r) = t2[r].derivatives().transpose();
}

}  // namespace alma::model
