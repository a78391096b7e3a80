#pragma once
// Random dense QPs of whole-body-controller size, for tests and `alma bench qp` (not used in control loops).
#include <Eigen/Core>

#include <cstdint>

namespace alma::wbc {

/// minimize 0.5 x'Hx + g'x  s.t.  A x = b,  lb <= C x <= ub.  H is stored full (symmetric).
struct DenseQp {
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  Eigen::MatrixXd C;
  Eigen::VectorXd lb, ub;
};

struct RandomQpOptions {
  int n = 42;                  ///< variables
  int m_eq = 18;               ///< equality rows (independent with probability 1)
  int m_in = 56;               ///< inequality rows
  double one_sided = 0.5;      ///< fraction of inequality rows with only one finite bound
  double cost_scale = 10.0;    ///< |g| relative to H: large values push many constraints active
  double hessian_cond = 1e3;   ///< approximate condition number of H
};

/// A feasible strictly convex QP: a random point x0 satisfies all rows (bounds within [0, 1] of C x0).
/// Deterministic for a given seed.
DenseQp MakeRandomQp(std::uint64_t seed, const RandomQpOptions& options = {});

/// A QP shaped like the whole-body-control problem of one control cycle (thesis sec. 2.4): variables
/// (generalized accelerations nv, contact forces 3 n_c), the floating-base rows of the equations of motion and
/// the stance-foot acceleration rows as equalities, friction pyramids (4 faces + unilateral normal force) and
/// two-sided joint-torque limits as inequalities; the cost tracks random accelerations and forces.
/// Random but physically scaled (robot mass about 57 kg). Deterministic for a given seed.
DenseQp MakeWbcLikeQp(std::uint64_t seed, int nv = 24, int n_contacts = 4, double mu = 0.6);

}  // namespace alma::wbc
