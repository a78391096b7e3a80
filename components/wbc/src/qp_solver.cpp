// Goldfarb-Idnani dual active-set QP solver (see qp_solver.hpp for the method and references).
#include "alma/wbc/qp_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace alma::wbc {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// Givens rotation [c s; -s c] [a; b] = [h; 0].
inline void Givens(double a, double b, double& c, double& s, double& h) {
  h = std::hypot(a, b);
  if (h == 0.0) {
    c = 1.0;
    s = 0.0;
    return;
  }
  c = a / h;
  s = b / h;
}

// Columns (i, j) of M <- (c col_i + s col_j, -s col_i + c col_j). rows[k]: rows 0..rows[k]-1 of column k may
// be nonzero (J starts upper triangular, so early rotations touch short columns).
inline void RotateColumns(Eigen::MatrixXd& M, Eigen::VectorXi& rows, int i, int j, double c, double s) {
  const int n = std::max(rows(i), rows(j));
  rows(i) = rows(j) = n;
  double* __restrict ci = M.col(i).data();
  double* __restrict cj = M.col(j).data();
  for (int k = 0; k < n; ++k) {
    const double a = ci[k];
    const double b = cj[k];
    ci[k] = c * a + s * b;
    cj[k] = -s * a + c * b;
  }
}
}  // namespace

const char* ToString(QpStatus status) {
  switch (status) {
    case QpStatus::Optimal: return "optimal";
    case QpStatus::Infeasible: return "infeasible";
    case QpStatus::MaxIterations: return "max_iterations";
    case QpStatus::NumericalFailure: return "numerical_failure";
    case QpStatus::InvalidInput: return "invalid_input";
  }
  return "unknown";
}

QpSolver::QpSolver(int max_n, int max_eq, int max_in, const QpSettings& settings)
    : max_n_(max_n), max_eq_(max_eq), max_in_(max_in), settings_(settings) {
  if (max_n <= 0 || max_eq < 0 || max_in < 0) {
    throw std::invalid_argument("QpSolver: capacities must be max_n > 0, max_eq >= 0, max_in >= 0 (got " +
                                std::to_string(max_n) + ", " + std::to_string(max_eq) + ", " +
                                std::to_string(max_in) + ")");
  }
  L_.setZero(max_n, max_n);
  J_.setZero(max_n, max_n);
  R_.setZero(max_n, max_n);
  d_.setZero(max_n);
  z_.setZero(max_n);
  r_.setZero(max_n);
  u_.setZero(max_n);
  x_.setZero(max_n);
  tmp_.setZero(max_n);
  cx_.setZero(max_in);
  row_norm_.setZero(max_in);
  active_.setZero(max_n);
  jrows_.setZero(max_n);
  guess_.setZero(max_in);
  result_.x.setZero(max_n);
  result_.y_eq.setZero(max_eq);
  result_.z_in.setZero(max_in);
  result_.in_state.setZero(max_in);
}

void QpSolver::SetActiveSetGuess(const Eigen::Ref<const Eigen::VectorXi>& in_state) {
  const int m = static_cast<int>(std::min<Eigen::Index>(in_state.size(), max_in_));
  guess_.setZero();
  guess_.head(m) = in_state.head(m);
  guess_pending_ = true;
}

double QpSolver::Normal(int id, int k) const {
  if (id < m_eq_) return (*A_)(id, k);
  const int i = (id - m_eq_) >> 1;
  return ((id - m_eq_) & 1) ? -(*C_)(i, k) : (*C_)(i, k);
}

double QpSolver::Rhs(int id) const {
  if (id < m_eq_) return (*b_)(id);
  const int i = (id - m_eq_) >> 1;
  return ((id - m_eq_) & 1) ? -(*ub_)(i) : (*lb_)(i);
}

double QpSolver::NormalDot(int id, const Eigen::VectorXd& v) const {
  if (id < m_eq_) return A_->row(id).dot(v.head(n_));
  const int i = (id - m_eq_) >> 1;
  const double cv = C_->row(i).dot(v.head(n_));
  return ((id - m_eq_) & 1) ? -cv : cv;
}

bool QpSolver::Validate() const {
  const auto& H = *H_;
  if (n_ <= 0 || n_ > max_n_ || H.cols() != n_ || g_->size() != n_) return false;
  if (m_eq_ > max_eq_ || m_in_ > max_in_) return false;
  if (m_eq_ > 0 && (A_->cols() != n_ || b_->size() != m_eq_)) return false;
  if (m_eq_ == 0 && b_->size() != 0) return false;
  if (m_in_ > 0 && (C_->cols() != n_ || lb_->size() != m_in_ || ub_->size() != m_in_)) return false;
  if (m_in_ == 0 && (lb_->size() != 0 || ub_->size() != 0)) return false;
  for (int j = 0; j < n_; ++j) {
    for (int i = j; i < n_; ++i) {
      if (!std::isfinite(H(i, j))) return false;
    }
  }
  if (!g_->allFinite()) return false;
  if (m_eq_ > 0 && (!A_->allFinite() || !b_->allFinite())) return false;
  if (m_in_ > 0 && !C_->allFinite()) return false;
  for (int i = 0; i < m_in_; ++i) {
    const double l = (*lb_)(i), u = (*ub_)(i);
    if (std::isnan(l) || std::isnan(u) || l > u || l == kInf || u == -kInf) return false;
  }
  return std::isfinite(settings_.regularization) && settings_.regularization >= 0.0;
}

bool QpSolver::Factorize() {
  const int n = n_;
  const auto& H = *H_;
  // L = lower(H) + reg I, right-looking Cholesky on columns.
  for (int j = 0; j < n; ++j) {
    L_.col(j).segment(j, n - j) = H.col(j).segment(j, n - j);
    L_(j, j) += settings_.regularization;
  }
  for (int j = 0; j < n; ++j) {
    const double djj = L_(j, j);
    const double scale = std::abs(H(j, j)) + settings_.regularization;
    if (!(djj > 1e-14 * scale) || !std::isfinite(djj)) return false;
    const double ljj = std::sqrt(djj);
    L_(j, j) = ljj;
    L_.col(j).segment(j + 1, n - j - 1) /= ljj;
    for (int k = j + 1; k < n; ++k) {
      L_.col(k).segment(k, n - k) -= L_(k, j) * L_.col(j).segment(k, n - k);
    }
  }
  // J = L^-T (upper triangular): column k solves L' y = e_k.
  for (int k = 0; k < n; ++k) {
    jrows_(k) = k + 1;
    double* y = J_.col(k).data();
    for (int i = k + 1; i < n; ++i) y[i] = 0.0;
    y[k] = 1.0 / L_(k, k);
    for (int i = k - 1; i >= 0; --i) {
      const double s = L_.col(i).segment(i + 1, k - i).dot(J_.col(k).segment(i + 1, k - i));
      y[i] = -s / L_(i, i);
    }
  }
  q_ = 0;
  return true;
}

void QpSolver::ComputeStep(int id, bool primal_dual) {
  const int n = n_, q = q_;
  if (id < m_eq_) {
    tmp_.head(n) = A_->row(id).transpose();
  } else {
    const int i = (id - m_eq_) >> 1;
    if ((id - m_eq_) & 1) {
      tmp_.head(n) = -C_->row(i).transpose();
    } else {
      tmp_.head(n) = C_->row(i).transpose();
    }
  }
  // d = J' n,  z = J2 d2
  d_.head(n).noalias() = J_.topLeftCorner(n, n).transpose() * tmp_.head(n);
  if (!primal_dual) return;
  z_.head(n).noalias() = J_.block(0, q, n, n - q) * d_.segment(q, n - q);
  // r = R^-1 d1 (back substitution)
  for (int i = q - 1; i >= 0; --i) {
    double s = d_(i);
    for (int k = i + 1; k < q; ++k) s -= R_(i, k) * r_(k);
    r_(i) = s / R_(i, i);
  }
}

bool QpSolver::AddConstraint(int id) {
  // Expects d_ = J' n_id. Rotates d(q+1..n-1) into d(q), J accordingly.
  const int n = n_, q = q_;
  const double dnorm = d_.head(n).norm();
  for (int j = n - 1; j > q; --j) {
    if (d_(j) == 0.0) continue;
    double c, s, h;
    Givens(d_(j - 1), d_(j), c, s, h);
    d_(j - 1) = h;
    d_(j) = 0.0;
    RotateColumns(J_, jrows_, j - 1, j, c, s);
  }
  if (!(std::abs(d_(q)) > settings_.dependency_tol * dnorm)) return false;
  for (int i = 0; i <= q; ++i) R_(i, q) = d_(i);
  active_(q) = id;
  ++q_;
  return true;
}

void QpSolver::DropConstraint(int pos) {
  const int n = n_, q = q_;
  const int id = active_(pos);
  if (id >= m_eq_) result_.in_state((id - m_eq_) >> 1) = 0;
  for (int c = pos; c < q - 1; ++c) {
    for (int i = 0; i <= c + 1; ++i) R_(i, c) = R_(i, c + 1);
    active_(c) = active_(c + 1);
    u_(c) = u_(c + 1);
  }
  // R is now upper Hessenberg in columns pos..q-2: restore the triangle with rotations of rows (j, j+1).
  for (int j = pos; j < q - 1; ++j) {
    double c, s, h;
    Givens(R_(j, j), R_(j + 1, j), c, s, h);
    R_(j, j) = h;
    R_(j + 1, j) = 0.0;
    for (int k = j + 1; k < q - 1; ++k) {
      const double a = R_(j, k), b = R_(j + 1, k);
      R_(j, k) = c * a + s * b;
      R_(j + 1, k) = -s * a + c * b;
    }
    RotateColumns(J_, jrows_, j, j + 1, c, s);
  }
  for (int i = 0; i < n; ++i) R_(i, q - 1) = 0.0;
  --q_;
}

void QpSolver::ComputePrimalDual() {
  // x = J1 R^-T b_A - J2 J2' g,   u = R^-1 (R^-T b_A + J1' g)   (KKT of the active set as equalities).
  const int n = n_, q = q_;
  const auto& g = *g_;
  for (int j = 0; j < n; ++j) d_(j) = J_.col(j).head(n).dot(g);
  // r_ <- a = R^-T b_A (forward substitution with R')
  for (int i = 0; i < q; ++i) {
    double s = Rhs(active_(i));
    for (int k = 0; k < i; ++k) s -= R_(k, i) * r_(k);
    r_(i) = s / R_(i, i);
  }
  x_.head(n).setZero();
  for (int j = 0; j < q; ++j) x_.head(n) += r_(j) * J_.col(j).head(n);
  for (int j = q; j < n; ++j) x_.head(n) -= d_(j) * J_.col(j).head(n);
  for (int i = 0; i < q; ++i) z_(i) = r_(i) + d_(i);
  for (int i = q - 1; i >= 0; --i) {
    double s = z_(i);
    for (int k = i + 1; k < q; ++k) s -= R_(i, k) * u_(k);
    u_(i) = s / R_(i, i);
  }
}

void QpSolver::Finish(QpStatus status) {
  const int n = n_;
  result_.status = status;
  result_.x.head(n) = x_.head(n);
  result_.y_eq.head(m_eq_).setZero();
  result_.z_in.head(m_in_).setZero();
  result_.n_active = 0;
  for (int k = 0; k < q_; ++k) {
    const int id = active_(k);
    if (id < m_eq_) {
      result_.y_eq(id) = u_(k);
    } else {
      const int i = (id - m_eq_) >> 1;
      result_.z_in(i) = ((id - m_eq_) & 1) ? -u_(k) : u_(k);
      ++result_.n_active;
    }
  }
  // Objective with the lower triangle of H only.
  const auto& H = *H_;
  double quad = 0.0;
  for (int j = 0; j < n; ++j) {
    quad += H(j, j) * x_(j) * x_(j);
    for (int i = j + 1; i < n; ++i) quad += 2.0 * H(i, j) * x_(i) * x_(j);
  }
  result_.objective = 0.5 * quad + g_->dot(x_.head(n));
  double viol = 0.0;
  for (int j = 0; j < m_eq_; ++j) viol = std::max(viol, std::abs(A_->row(j).dot(x_.head(n)) - (*b_)(j)));
  for (int i = 0; i < m_in_; ++i) {
    const double cx = C_->row(i).dot(x_.head(n));
    viol = std::max(viol, std::max((*lb_)(i) - cx, cx - (*ub_)(i)));
  }
  result_.max_violation = viol;
  prev_n_ = n_;
  prev_eq_ = m_eq_;
  prev_in_ = m_in_;
}

QpStatus QpSolver::Solve(const Eigen::Ref<const Eigen::MatrixXd>& H, const Eigen::Ref<const Eigen::VectorXd>& g,
                         const Eigen::Ref<const Eigen::MatrixXd>& A_eq, const Eigen::Ref<const Eigen::VectorXd>& b_eq,
                         const Eigen::Ref<const Eigen::MatrixXd>& C, const Eigen::Ref<const Eigen::VectorXd>& lb,
                         const Eigen::Ref<const Eigen::VectorXd>& ub) {
  H_ = &H;
  g_ = &g;
  A_ = &A_eq;
  b_ = &b_eq;
  C_ = &C;
  lb_ = &lb;
  ub_ = &ub;
  n_ = static_cast<int>(H.rows());
  m_eq_ = static_cast<int>(A_eq.rows());
  m_in_ = static_cast<int>(C.rows());
  result_.iterations = 0;
  q_ = 0;

  const bool use_guess =
      guess_pending_ || (settings_.warm_start && prev_n_ == n_ && prev_eq_ == m_eq_ && prev_in_ == m_in_);
  if (!guess_pending_ && use_guess) guess_.head(std::max(0, std::min(m_in_, max_in_))) =
      result_.in_state.head(std::max(0, std::min(m_in_, max_in_)));
  guess_pending_ = false;

  if (!Validate()) {
    n_ = std::min(std::max(n_, 0), max_n_);
    m_eq_ = std::min(std::max(m_eq_, 0), max_eq_);
    m_in_ = std::min(std::max(m_in_, 0), max_in_);
    result_.status = QpStatus::InvalidInput;
    result_.iterations = 0;
    result_.n_active = 0;
    result_.objective = std::numeric_limits<double>::quiet_NaN();
    result_.max_violation = std::numeric_limits<double>::quiet_NaN();
    result_.in_state.setZero();
    prev_n_ = -1;
    return result_.status;
  }
  result_.in_state.head(m_in_).setZero();
  if (!Factorize()) {
    x_.head(n_).setZero();
    Finish(QpStatus::NumericalFailure);
    return result_.status;
  }
  for (int i = 0; i < m_in_; ++i) row_norm_(i) = std::max(C.row(i).norm(), 1e-300);
  const double tol = settings_.feasibility_tol;

  // Equalities first (never dropped); dependent ones are skipped and checked for consistency below.
  bool has_redundant = false;
  for (int j = 0; j < m_eq_; ++j) {
    ComputeStep(j, false);
    if (!AddConstraint(j)) has_redundant = true;
  }
  // Warm start: the guessed inequality rows enter the factorisation; rows with the wrong dual sign leave.
  if (use_guess) {
    for (int i = 0; i < m_in_; ++i) {
      const int s = guess_(i);
      if (s == 0 || q_ >= n_) continue;
      if (s > 0 && !std::isfinite(lb(i))) continue;
      if (s < 0 && !std::isfinite(ub(i))) continue;
      const int id = m_eq_ + 2 * i + (s < 0 ? 1 : 0);
      ComputeStep(id, false);
      if (AddConstraint(id)) result_.in_state(i) = s > 0 ? 1 : -1;
    }
  }
  auto polish = [&]() {
    // Exact primal-dual point of the current active set; drop inequalities with a negative multiplier.
    for (;;) {
      ComputePrimalDual();
      int worst = -1;
      double most_negative = -1e-12;
      for (int k = 0; k < q_; ++k) {
        if (active_(k) >= m_eq_ && u_(k) < most_negative) {
          most_negative = u_(k);
          worst = k;
        }
      }
      if (worst < 0) break;
      DropConstraint(worst);
      ++result_.iterations;
    }
    for (int k = 0; k < q_; ++k) {
      if (active_(k) >= m_eq_) u_(k) = std::max(u_(k), 0.0);
    }
  };
  polish();
  if (has_redundant) {
    for (int j = 0; j < m_eq_; ++j) {
      if (std::abs(A_eq.row(j).dot(x_.head(n_)) - b_eq(j)) > tol * (1.0 + std::abs(b_eq(j))) *
                                                                    std::max(1.0, A_eq.row(j).norm())) {
        Finish(QpStatus::Infeasible);
        return result_.status;
      }
    }
  }

  bool polished = false;
  for (;;) {
    // Step 1: most violated inactive inequality (normalised by the row norm).
    cx_.head(m_in_).noalias() = C * x_.head(n_);
    int p = -1;
    double worst = -tol;
    for (int i = 0; i < m_in_; ++i) {
      if (result_.in_state(i) != 0) continue;
      const double vl = (cx_(i) - lb(i)) / row_norm_(i);
      const double vu = (ub(i) - cx_(i)) / row_norm_(i);
      if (vl < worst) {
        worst = vl;
        p = m_eq_ + 2 * i;
      }
      if (vu < worst) {
        worst = vu;
        p = m_eq_ + 2 * i + 1;
      }
    }
    if (p < 0) {
      if (polished) {
        Finish(QpStatus::Optimal);
        return result_.status;
      }
      polish();
      polished = true;
      continue;
    }
    polished = false;
    const int row = (p - m_eq_) >> 1;
    double up = 0.0;  // multiplier of p while it is being added
    double s = NormalDot(p, x_) - Rhs(p);
    // Step 2: partial (dual) and full (primal) steps until p is active.
    for (;;) {
      if (result_.iterations >= settings_.max_iterations) {
        Finish(QpStatus::MaxIterations);
        return result_.status;
      }
      ++result_.iterations;
      ComputeStep(p, true);
      double t1 = kInf;
      int l = -1;
      for (int k = 0; k < q_; ++k) {
        if (active_(k) >= m_eq_ && r_(k) > 1e-15) {
          const double ratio = u_(k) / r_(k);
          if (ratio < t1) {
            t1 = ratio;
            l = k;
          }
        }
      }
      const double d2 = d_.segment(q_, n_ - q_).squaredNorm();
      const double dn = d_.head(n_).squaredNorm();
      const bool full = q_ < n_ && d2 > settings_.dependency_tol * settings_.dependency_tol * dn;
      if (!full) {
        if (l < 0) {
          Finish(QpStatus::Infeasible);
          return result_.status;
        }
        for (int k = 0; k < q_; ++k) {
          u_(k) -= t1 * r_(k);
          if (active_(k) >= m_eq_) u_(k) = std::max(u_(k), 0.0);
        }
        up += t1;
        DropConstraint(l);
        continue;
      }
      const double t2 = -s / d2;
      const double t = std::min(t1, t2);
      x_.head(n_) += t * z_.head(n_);
      for (int k = 0; k < q_; ++k) {
        u_(k) -= t * r_(k);
        if (active_(k) >= m_eq_) u_(k) = std::max(u_(k), 0.0);
      }
      up += t;
      if (t2 <= t1) {
        if (!AddConstraint(p)) {
          Finish(QpStatus::NumericalFailure);
          return result_.status;
        }
        u_(q_ - 1) = up;
        result_.in_state(row) = ((p - m_eq_) & 1) ? -1 : 1;
        break;
      }
      DropConstraint(l);
      s = NormalDot(p, x_) - Rhs(p);
    }
  }
}

}  // namespace alma::wbc
