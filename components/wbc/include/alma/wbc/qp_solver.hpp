#pragma once
// Dense strictly convex QP solver: Goldfarb-Idnani dual active-set method.
//
//   minimize    0.5 x' H x + g' x                       x in R^n
//   subject to  A_eq x  = b_eq                          (m_eq rows)
//               lb_i <= C_i x <= ub_i, i = 0..m_in-1    (m_in rows, +-inf for an absent side)
//
// Used by the whole-body controller (thesis sec. 2.4, refs [20, 21]) for every level of the hierarchical QP.
// Method: D. Goldfarb, A. Idnani, "A numerically stable dual method for solving strictly convex quadratic
// programs", Math. Programming 27 (1983). H = L L' (Cholesky); the active-set normals N satisfy
// L^-1 N = Q [R; 0]; the solver keeps J = L^-T Q and the upper-triangular R and updates both with Givens
// rotations when a constraint enters or leaves the active set (O(n^2) per change).
//
// Real-time contract: every buffer is sized in the constructor (max n, max m_eq, max m_in); Solve() allocates
// nothing and never throws, it returns a status.
#include <Eigen/Core>

#include <cstdint>

namespace alma::wbc {

enum class QpStatus : std::uint8_t {
  Optimal,           ///< KKT point found (strictly convex: the unique minimiser).
  Infeasible,        ///< the constraints admit no point (detected by the dual: unbounded dual step).
  MaxIterations,     ///< iteration guard hit; x is the last (dual feasible, primal infeasible) iterate.
  NumericalFailure,  ///< H + reg I not positive definite, or a factorisation update broke down.
  InvalidInput,      ///< sizes above the capacity, non-finite data, or lb > ub.
};

/// Short name of a status ("optimal", "infeasible", ...).
const char* ToString(QpStatus status);

struct QpSettings {
  int max_iterations = 500;       ///< guard on active-set iterations (partial + full steps).
  double regularization = 0.0;    ///< Tikhonov term: H + regularization * I is factorised (semidefinite H).
  double feasibility_tol = 1e-9;  ///< a row counts as violated if its violation / ||row|| exceeds this.
  double dependency_tol = 1e-10;  ///< relative size under which a new normal is linearly dependent.
  bool warm_start = false;        ///< start from the active set of the previous Solve() with the same sizes.
};

/// Outcome of one Solve(). Vectors are sized to the capacity; only head(n), head(m_eq), head(m_in) are valid.
struct QpResult {
  QpStatus status = QpStatus::InvalidInput;
  int iterations = 0;          ///< active-set iterations (each partial or full step).
  int n_active = 0;            ///< active inequality rows at the solution.
  double objective = 0.0;      ///< 0.5 x'Hx + g'x (without the regularisation term).
  double max_violation = 0.0;  ///< max over rows of |A_eq x - b_eq| and the bound violations of C x.
  Eigen::VectorXd x;           ///< primal solution (n).
  Eigen::VectorXd y_eq;        ///< equality multipliers (m_eq): H x + g = A_eq' y_eq + C' z_in.
  Eigen::VectorXd z_in;        ///< inequality multipliers (m_in): >= 0 at an active lower bound, <= 0 at an
                               ///< active upper bound, 0 if inactive.
  Eigen::VectorXi in_state;    ///< per inequality row: +1 lower bound active, -1 upper bound active, 0 inactive.
};

class QpSolver {
 public:
  /// Capacities; throws std::invalid_argument on negative sizes or max_n == 0.
  QpSolver(int max_n, int max_eq, int max_in, const QpSettings& settings = {});

  /// Solves the QP. Sizes are taken from the arguments: n = H.rows(), m_eq = A_eq.rows(), m_in = C.rows()
  /// (A_eq, C may have 0 rows; their column count must then still be n or 0). Only the lower triangle of H is
  /// read. Pass Eigen blocks or matrices (an expression that needs a temporary would allocate).
  /// Never throws, never allocates.
  QpStatus Solve(const Eigen::Ref<const Eigen::MatrixXd>& H, const Eigen::Ref<const Eigen::VectorXd>& g,
                 const Eigen::Ref<const Eigen::MatrixXd>& A_eq, const Eigen::Ref<const Eigen::VectorXd>& b_eq,
                 const Eigen::Ref<const Eigen::MatrixXd>& C, const Eigen::Ref<const Eigen::VectorXd>& lb,
                 const Eigen::Ref<const Eigen::VectorXd>& ub);

  /// Sets the active-set guess for the next Solve() (in_state convention of QpResult, size m_in), used once
  /// even when settings().warm_start is false. Entries that are linearly dependent or have the wrong dual
  /// sign are dropped by Solve(). Not real-time critical but allocation-free.
  void SetActiveSetGuess(const Eigen::Ref<const Eigen::VectorXi>& in_state);

  const QpResult& result() const { return result_; }
  QpSettings& settings() { return settings_; }
  const QpSettings& settings() const { return settings_; }
  int max_n() const { return max_n_; }
  int max_eq() const { return max_eq_; }
  int max_in() const { return max_in_; }

 private:
  // Constraint ids in the active set: [0, m_eq) equalities; m_eq + 2 i lower bound of row i (C_i x >= lb_i);
  // m_eq + 2 i + 1 upper bound of row i (-C_i x >= -ub_i).
  bool Validate() const;
  bool Factorize();
  bool AddConstraint(int id);     // updates J, R with d_ = J' n_id; false if n_id depends on the active set
  void DropConstraint(int pos);   // removes active_[pos], retriangularises R, rotates J
  void ComputeStep(int id, bool primal_dual);  // d_ = J' n; if primal_dual also z_ = J2 d2, r_ = R^-1 d1
  void ComputePrimalDual();       // x, u from the factorisation: exact for the current active set
  double Normal(int id, int k) const;
  double NormalDot(int id, const Eigen::VectorXd& v) const;  // n_id' v (head n)
  double Rhs(int id) const;
  void Finish(QpStatus status);

  int max_n_, max_eq_, max_in_;
  QpSettings settings_;
  QpResult result_;

  // Problem views of the current Solve (valid only inside it).
  const Eigen::Ref<const Eigen::MatrixXd>* H_ = nullptr;
  const Eigen::Ref<const Eigen::VectorXd>* g_ = nullptr;
  const Eigen::Ref<const Eigen::MatrixXd>* A_ = nullptr;
  const Eigen::Ref<const Eigen::VectorXd>* b_ = nullptr;
  const Eigen::Ref<const Eigen::MatrixXd>* C_ = nullptr;
  const Eigen::Ref<const Eigen::VectorXd>* lb_ = nullptr;
  const Eigen::Ref<const Eigen::VectorXd>* ub_ = nullptr;
  int n_ = 0, m_eq_ = 0, m_in_ = 0;
  int prev_n_ = -1, prev_eq_ = -1, prev_in_ = -1;  // sizes of the last solve (warm start validity)
  bool guess_pending_ = false;

  // Workspace (capacity sized).
  Eigen::MatrixXd L_;        // Cholesky factor (lower), n x n
  Eigen::MatrixXd J_;        // L^-T Q, n x n
  Eigen::MatrixXd R_;        // upper triangular, n x n (q x q used)
  Eigen::VectorXd d_, z_, r_, u_, x_, tmp_, cx_, row_norm_;
  Eigen::VectorXi active_;   // ids of active constraints, q used
  Eigen::VectorXi jrows_;    // nonzero row extent of each column of J
  Eigen::VectorXi guess_;    // in_state guess for the next solve
  int q_ = 0;
};

}  // namespace alma::wbc
