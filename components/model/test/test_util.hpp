#pragma once
// Shared helpers for the model tests: fixture paths, random states, tangent finite differences.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <string>

#include "alma/model/algorithms.hpp"
#include "alma/model/model.hpp"

namespace alma::model::test {

inline std::string AlmaCUrdf() { return std::string(ALMA_SOURCE_DIR) + "/config/robot/alma_c.urdf"; }
inline std::string Fixture(const std::string& name) {
  return std::string(ALMA_SOURCE_DIR) + "/components/model/test/data/" + name;
}
/// The third-party ANYmal C description (absent in a fresh clone: tests skip).
inline std::string AnymalUrdf() { return std::string(ALMA_SOURCE_DIR) + "/../shared/data/anymal_c/anymal.urdf"; }
inline bool HaveAnymal() { return std::filesystem::exists(AnymalUrdf()); }

#define ALMA_SKIP_WITHOUT_ANYMAL()                                                                    \
  if (!::alma::model::test::HaveAnymal()) {                                                         \
    GTEST_SKIP() << "no " << ::alma::model::test::AnymalUrdf() << " (../shared is absent)";         \
  }

inline Eigen::VectorXd RandomVelocity(const Model& model, std::mt19937& rng, double scale = 1.0) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Eigen::VectorXd v(model.nv());
  for (int i = 0; i < model.nv(); ++i) v[i] = u(rng);
  return v;
}

inline Eigen::VectorXd Plus(const Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& dq) {
  Eigen::VectorXd out(model.nq());
  Integrate(model, q, dq, out);
  return out;
}

/// Central differences of f(q (+) dq) over the nv tangent directions; f returns a vector of size m.
template <typename F>
Eigen::MatrixXd TangentFiniteDifference(const Model& model, const Eigen::VectorXd& q, F f, double eps = 1e-6) {
  Eigen::VectorXd dq = Eigen::VectorXd::Zero(model.nv());
  Eigen::MatrixXd out;
  for (int k = 0; k < model.nv(); ++k) {
    dq.setZero();
    dq[k] = eps;
    const Eigen::VectorXd fp = f(Plus(model, q, dq));
    dq[k] = -eps;
    const Eigen::VectorXd fm = f(Plus(model, q, dq));
    if (k == 0) out.resize(fp.size(), model.nv());
    out.col(k) = (fp - fm) / (2.0 * eps);
  }
  return out;
}

/// Relative error ||a - b|| / max(1, ||b||) (max norm).
inline double RelError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

/// Rotation vector of R (log map).
inline Eigen::Vector3d Log(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

}  // namespace alma::model::test
