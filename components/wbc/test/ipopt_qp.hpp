#pragma once
// Test support: an independent reference QP/NLP solve with Ipopt (coinor-libipopt-dev).
//   minimize 0.5 x'Hx + g'x  s.t.  A x = b,  lb <= C x <= ub   (H symmetric, full matrix given)
#include "alma/wbc/hierarchical_qp.hpp"

#include <Eigen/Core>

namespace alma::wbc::test {

struct IpoptQpResult {
  bool ok = false;
  int status = 0;  // Ipopt ApplicationReturnStatus
  Eigen::VectorXd x;
  double objective = 0.0;
};

/// Solves the QP with Ipopt to tolerance `tol` (print level 0). x0: optional start (empty: zeros).
IpoptQpResult SolveWithIpopt(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::MatrixXd& A,
                             const Eigen::VectorXd& b, const Eigen::MatrixXd& C, const Eigen::VectorXd& lb,
                             const Eigen::VectorXd& ub, double tol = 1e-11);

/// The same hierarchy as `hqp` (its current task data) solved as a sequence of Ipopt problems in x and the
/// level's slacks, with the higher levels' equality results (A_k x = A_k x_k) and inequality slacks
/// (C_k x <= max(d_k, C_k x_k)) as explicit constraints. *ok (optional) is false if an Ipopt solve failed.
Eigen::VectorXd SolveHierarchyWithIpopt(const HierarchicalQp& hqp, bool* ok = nullptr);

}  // namespace alma::wbc::test
