// Random QPs for tests and benchmarks.
#include "alma/wbc/qp_problems.hpp"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <limits>
#include <random>

namespace alma::wbc {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

Eigen::MatrixXd RandomMatrix(std::mt19937_64& rng, int rows, int cols) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd M(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) M(i, j) = normal(rng);
  return M;
}

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}
}  // namespace

DenseQp MakeRandomQp(std::uint64_t seed, const RandomQpOptions& o) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int n = o.n;
  DenseQp qp;
  // H = Q diag(lambda) Q' with log-uniform eigenvalues in [1, cond].
  const Eigen::MatrixXd G = RandomMatrix(rng, n, n);
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(G);
  const Eigen::MatrixXd Q = qr.householderQ();
  Eigen::VectorXd lambda(n);
  for (int i = 0; i < n; ++i) lambda(i) = std::pow(o.hessian_cond, unit(rng));
  qp.H = Q * lambda.asDiagonal() * Q.transpose();
  qp.H = 0.5 * (qp.H + qp.H.transpose()).eval();
  qp.g = o.cost_scale * RandomMatrix(rng, n, 1);
  const Eigen::VectorXd x0 = RandomMatrix(rng, n, 1);
  qp.A = RandomMatrix(rng, o.m_eq, n);
  qp.b = qp.A * x0;
  qp.C = RandomMatrix(rng, o.m_in, n);
  const Eigen::VectorXd cx = qp.C * x0;
  qp.lb.resize(o.m_in);
  qp.ub.resize(o.m_in);
  for (int i = 0; i < o.m_in; ++i) {
    qp.lb(i) = cx(i) - unit(rng);
    qp.ub(i) = cx(i) + unit(rng);
    if (unit(rng) < o.one_sided) {
      if (unit(rng) < 0.5) {
        qp.lb(i) = -kInf;
      } else {
        qp.ub(i) = kInf;
      }
    }
  }
  return qp;
}

DenseQp MakeWbcLikeQp(std::uint64_t seed, int nv, int n_contacts, double mu) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const int nj = nv - 6;
  const int nf = 3 * n_contacts;
  const int n = nv + nf;
  const double mass = 56.8;
  const Eigen::Vector3d gravity(0, 0, -9.81);

  // Mass matrix: base block of a 57 kg body, joint blocks of light links, random coupling.
  Eigen::MatrixXd B = 0.3 * RandomMatrix(rng, nv, nv);
  Eigen::MatrixXd M = B * B.transpose();
  M.topLeftCorner(3, 3) += mass * Eigen::Matrix3d::Identity();
  M.block(3, 3, 3, 3) += Eigen::Vector3d(1.5, 4.0, 4.5).asDiagonal();
  for (int j = 6; j < nv; ++j) M(j, j) += 0.05 + 0.1 * std::abs(unit(rng));
  Eigen::VectorXd h = Eigen::VectorXd::Zero(nv);  // nonlinear effects: gravity on the base + random joints
  h.head(3) = -mass * gravity;
  for (int j = 6; j < nv; ++j) h(j) = 5.0 * unit(rng);

  // Contact Jacobians (world aligned): base part [I, -[p]x], leg i moves joints 3i..3i+2.
  Eigen::MatrixXd Jc = Eigen::MatrixXd::Zero(nf, nv);
  for (int c = 0; c < n_contacts; ++c) {
    const Eigen::Vector3d p(((c & 1) ? -0.35 : 0.35) + 0.05 * unit(rng), ((c & 2) ? -0.2 : 0.2) + 0.05 * unit(rng),
                            -0.5 + 0.05 * unit(rng));
    Jc.block(3 * c, 0, 3, 3).setIdentity();
    Jc.block(3 * c, 3, 3, 3) = -Skew(p);
    if (6 + 3 * c + 3 <= nv) Jc.block(3 * c, 6 + 3 * c, 3, 3) = 0.4 * RandomMatrix(rng, 3, 3);
  }
  const Eigen::VectorXd jdotv = 0.5 * RandomMatrix(rng, nf, 1);

  DenseQp qp;
  // Equalities: floating-base rows  M_b vdot - J_cb' f = -h_b,  stance feet  J_c vdot = -Jdot v.
  qp.A = Eigen::MatrixXd::Zero(6 + nf, n);
  qp.b = Eigen::VectorXd::Zero(6 + nf);
  qp.A.topLeftCorner(6, nv) = M.topRows(6);
  qp.A.block(0, nv, 6, nf) = -Jc.leftCols(6).transpose();
  qp.b.head(6) = -h.head(6);
  qp.A.block(6, 0, nf, nv) = Jc;
  qp.b.tail(nf) = -jdotv;

  // A feasible point: equal vertical forces, minimum-norm accelerations.
  Eigen::VectorXd f0 = Eigen::VectorXd::Zero(nf);
  for (int c = 0; c < n_contacts; ++c) f0(3 * c + 2) = mass * 9.81 / n_contacts;
  const Eigen::MatrixXd Aa = qp.A.leftCols(nv);
  const Eigen::VectorXd rhs = qp.b - qp.A.rightCols(nf) * f0;
  const Eigen::VectorXd a0 = Aa.completeOrthogonalDecomposition().solve(rhs);
  const Eigen::VectorXd tau0 = M.bottomRows(nj) * a0 + h.tail(nj) - Jc.rightCols(nj).transpose() * f0;

  // Inequalities: torque limits (nj rows, two-sided), friction pyramid (4 faces) + 0 <= f_z <= f_max.
  const int m_in = nj + 5 * n_contacts;
  qp.C = Eigen::MatrixXd::Zero(m_in, n);
  qp.lb = Eigen::VectorXd::Constant(m_in, -kInf);
  qp.ub = Eigen::VectorXd::Constant(m_in, kInf);
  for (int j = 0; j < nj; ++j) {
    const double tau_max = std::max(40.0, 1.2 * std::abs(tau0(j)));
    qp.C.block(j, 0, 1, nv) = M.row(6 + j);
    qp.C.block(j, nv, 1, nf) = -Jc.col(6 + j).transpose();
    qp.lb(j) = -tau_max - h(6 + j);
    qp.ub(j) = tau_max - h(6 + j);
  }
  for (int c = 0; c < n_contacts; ++c) {
    const int r = nj + 5 * c;
    const int fx = nv + 3 * c, fy = fx + 1, fz = fx + 2;
    qp.C(r + 0, fx) = 1.0, qp.C(r + 0, fz) = mu, qp.lb(r + 0) = 0.0;   //  f_x + mu f_z >= 0
    qp.C(r + 1, fx) = -1.0, qp.C(r + 1, fz) = mu, qp.lb(r + 1) = 0.0;  // -f_x + mu f_z >= 0
    qp.C(r + 2, fy) = 1.0, qp.C(r + 2, fz) = mu, qp.lb(r + 2) = 0.0;
    qp.C(r + 3, fy) = -1.0, qp.C(r + 3, fz) = mu, qp.lb(r + 3) = 0.0;
    qp.C(r + 4, fz) = 1.0, qp.lb(r + 4) = 0.0, qp.ub(r + 4) = 4.0 * mass * 9.81;
  }

  // Cost: track random accelerations (weight 1) and forces outside the cones (weight 0.1), regularise.
  Eigen::VectorXd a_ref = 20.0 * RandomMatrix(rng, nv, 1);
  Eigen::VectorXd f_ref = f0;
  for (int k = 0; k < nf; ++k) f_ref(k) += 250.0 * unit(rng);
  Eigen::VectorXd w(n);
  w.head(nv).setConstant(1.0);
  w.tail(nf).setConstant(0.1);
  qp.H = Eigen::MatrixXd(w.asDiagonal());
  qp.H.diagonal().array() += 1e-6;
  const Eigen::MatrixXd T = 0.5 * RandomMatrix(rng, 6, nv);  // a coupled task (like a swing-foot Jacobian)
  qp.H.topLeftCorner(nv, nv) += T.transpose() * T;
  qp.g = Eigen::VectorXd(n);
  qp.g.head(nv) = -a_ref;
  qp.g.tail(nf) = -0.1 * f_ref;
  return qp;
}

}  // namespace alma::wbc
