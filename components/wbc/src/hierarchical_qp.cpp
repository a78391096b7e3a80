// Hierarchical QP after Bellicoso et al. 2016 (thesis sec. 2.4, refs [20, 21]); see hierarchical_qp.hpp.
#include "alma/wbc/hierarchical_qp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>

namespace alma::wbc {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

HqpTask::HqpTask(const HqpTaskSpec& spec, int n) : weight(spec.weight), spec_(spec) {
  A_.setZero(spec.max_eq, n);
  b_.setZero(spec.max_eq);
  C_.setZero(spec.max_in, n);
  d_.setZero(spec.max_in);
}

bool HqpTask::SetSizes(int m_eq, int m_in) {
  valid_ = m_eq >= 0 && m_in >= 0 && m_eq <= spec_.max_eq && m_in <= spec_.max_in;
  m_eq_ = valid_ ? m_eq : 0;
  m_in_ = valid_ ? m_in : 0;
  return valid_;
}

HierarchicalQp::HierarchicalQp(int n, const std::vector<HqpTaskSpec>& tasks, const HqpSettings& settings)
    : n_(n), settings_(settings) {
  if (n <= 0) throw std::invalid_argument("HierarchicalQp: n must be > 0, got " + std::to_string(n));
  if (tasks.empty()) throw std::invalid_argument("HierarchicalQp: the task stack is empty");
  std::set<std::string> names;
  std::map<int, std::vector<int>> by_priority;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const HqpTaskSpec& t = tasks[i];
    if (t.max_eq < 0 || t.max_in < 0 || t.priority < 0 || !(t.weight > 0.0) || !std::isfinite(t.weight)) {
      throw std::invalid_argument("HierarchicalQp: task '" + t.name +
                                  "': expected max_eq >= 0, max_in >= 0, priority >= 0 and a finite weight > 0");
    }
    if (!names.insert(t.name).second) {
      throw std::invalid_argument("HierarchicalQp: duplicate task name '" + t.name + "'");
    }
    tasks_.emplace_back(t, n);
    by_priority[t.priority].push_back(static_cast<int>(i));
  }
  int total_in = 0, total_soft = 0, max_level_eq = 0, max_level_vars = n, max_level_in = 0, level0_eq = 0;
  for (const auto& [priority, ids] : by_priority) {
    Level level;
    level.tasks = ids;
    level.max_in_before = total_in;
    for (int id : ids) {
      const HqpTaskSpec& t = tasks[id];
      level.max_eq += t.max_eq;
      (t.hard_inequalities ? level.max_hard : level.max_soft) += t.max_in;
    }
    if (levels_.empty()) {
      level0_eq = level.max_eq;
    } else {
      for (int id : ids) level0_eq += tasks[id].hard_equalities ? tasks[id].max_eq : 0;  // weighted-mode rows
    }
    total_in += level.max_soft + level.max_hard;
    total_soft += level.max_soft;
    max_level_eq = std::max(max_level_eq, level.max_eq);
    max_level_vars = std::max(max_level_vars, n + level.max_soft);
    max_level_in = std::max(max_level_in, level.max_in_before + level.max_soft + level.max_hard);
    level_solvers_.push_back(std::make_unique<QpSolver>(n + level.max_soft, 1, std::max(
        1, level.max_in_before + level.max_soft + level.max_hard), settings_.qp));
    levels_.push_back(std::move(level));
  }
  const int weighted_vars = n + total_soft;
  weighted_solver_ = std::make_unique<QpSolver>(weighted_vars, std::max(1, level0_eq), std::max(1, total_in),
                                                settings_.qp);
  const int nvar = std::max(max_level_vars, weighted_vars);
  const int nin = std::max(1, std::max(max_level_in, total_in));
  const int neq = std::max(1, std::max(max_level_eq, level0_eq));
  Z_.setZero(n, n);
  Zt_.setZero(n, n);
  W_.setZero(n, n);
  Abar_.setZero(neq, n);
  M_.setZero(neq, n);
  Mt_.setZero(n, neq);
  V_.setZero(n, n);
  Hq_.setZero(nvar, nvar);
  Aq_.setZero(neq, nvar);
  Cq_.setZero(nin, nvar);
  Chi_.setZero(nin, n);
  bbar_.setZero(neq);
  perm_.setZero(neq);
  zp_.setZero(n);
  tau_.setZero(n);
  wtmp_.setZero(n);
  gq_.setZero(nvar);
  bq_.setZero(neq);
  lbq_.setConstant(nin, -kInf);
  ubq_.setZero(nin);
  dhi_.setZero(nin);
  res_.setZero(std::max(nin, neq));
  result_.x.setZero(n);
  result_.level_cost.setZero(num_levels());
  result_.null_dim.setZero(num_levels());
}

HierarchicalQp::~HierarchicalQp() = default;
HierarchicalQp::HierarchicalQp(HierarchicalQp&&) noexcept = default;
HierarchicalQp& HierarchicalQp::operator=(HierarchicalQp&&) noexcept = default;

int HierarchicalQp::TaskIndex(const std::string& name) const {
  for (int i = 0; i < num_tasks(); ++i) {
    if (tasks_[i].spec().name == name) return i;
  }
  throw std::invalid_argument("HierarchicalQp: no task named '" + name + "'");
}

bool HierarchicalQp::CheckTasks() {
  for (int i = 0; i < num_tasks(); ++i) {
    const HqpTask& t = tasks_[i];
    const bool ok = t.valid() && std::isfinite(t.weight) && t.weight > 0.0 && t.A().allFinite() &&
                    t.b().allFinite() && t.C().allFinite() && !t.d().hasNaN();
    if (!ok) {
      result_.invalid_task = i;
      return false;
    }
  }
  return true;
}

QpStatus HierarchicalQp::Solve(HqpMode mode) {
  result_.failed_level = -1;
  result_.invalid_task = -1;
  result_.iterations = 0;
  result_.variables = 0;
  if (!CheckTasks()) {
    result_.status = QpStatus::InvalidInput;
    return result_.status;
  }
  result_.status = mode == HqpMode::Hierarchical ? SolveHierarchical() : SolveWeighted();
  // Level costs at the returned x: 0.5 sum_t w_t (|A_t x - b_t|^2 + |max(0, C_t x - d_t)|^2) (soft rows).
  const auto x = result_.x.head(n_);
  for (int p = 0; p < num_levels(); ++p) {
    double cost = 0.0;
    for (int id : levels_[p].tasks) {
      const HqpTask& t = tasks_[id];
      for (int i = 0; i < t.m_eq(); ++i) {
        const double e = t.A().row(i).dot(x) - t.b()(i);
        cost += t.weight * e * e;
      }
      if (t.spec().hard_inequalities) continue;
      for (int i = 0; i < t.m_in(); ++i) {
        const double w = std::max(0.0, t.C().row(i).dot(x) - t.d()(i));
        cost += t.weight * w * w;
      }
    }
    result_.level_cost(p) = 0.5 * cost;
  }
  return result_.status;
}

int HierarchicalQp::FactorRows(int m, int r) {
  // Column-pivoted Householder QR of Mt = (A Z)' (r x m): Mt P = Q [R; 0]; null(A Z) = Q(:, k:r).
  rank_ = 0;
  if (m == 0 || r == 0) return 0;
  Mt_.topLeftCorner(r, m) = M_.topLeftCorner(m, r).transpose();
  for (int c = 0; c < m; ++c) perm_(c) = c;
  const int kmax = std::min(r, m);
  double first = 0.0;
  int k = 0;
  for (int j = 0; j < kmax; ++j) {
    int best = j;
    double best_norm = -1.0;
    for (int c = j; c < m; ++c) {
      const double nc = Mt_.col(c).segment(j, r - j).squaredNorm();
      if (nc > best_norm) {
        best_norm = nc;
        best = c;
      }
    }
    best_norm = std::sqrt(best_norm);
    if (j == 0) first = best_norm;
    if (!(best_norm > settings_.rank_tol * std::max(first, 1e-300)) || best_norm == 0.0) break;
    if (best != j) {
      Mt_.col(j).segment(0, r).swap(Mt_.col(best).segment(0, r));
      std::swap(perm_(j), perm_(best));
    }
    // Reflector H = I - tau v v' with H x = alpha e1.
    auto x = Mt_.col(j).segment(j, r - j);
    const double alpha = x(0) >= 0.0 ? -best_norm : best_norm;
    auto v = V_.col(j).segment(0, r - j);
    v = x;
    v(0) -= alpha;
    const double vv = v.squaredNorm();
    tau_(j) = vv > 0.0 ? 2.0 / vv : 0.0;
    for (int c = j + 1; c < m; ++c) {
      auto col = Mt_.col(c).segment(j, r - j);
      col -= (tau_(j) * v.dot(col)) * v;
    }
    x.setZero();
    x(0) = alpha;
    ++k;
  }
  rank_ = k;
  return k;
}

void HierarchicalQp::ShrinkNullSpace(int k, int r) {
  // Z <- Z Q(:, k:r) with Q = H_0 H_1 ... H_{k-1}: form W = Q(:, k:r) by backward accumulation (r x (r - k)),
  // then one product (skipped while Z is still the identity).
  if (k == 0) return;
  const int nr = r - k;
  auto W = W_.topLeftCorner(r, nr);
  W.setZero();
  for (int c = 0; c < nr; ++c) W(k + c, c) = 1.0;
  for (int j = k - 1; j >= 0; --j) {
    const auto v = V_.col(j).segment(0, r - j);
    auto B = W.middleRows(j, r - j);
    wtmp_.head(nr).noalias() = B.transpose() * v;
    B.noalias() -= (tau_(j) * v) * wtmp_.head(nr).transpose();
  }
  if (z_identity_) {
    Z_.leftCols(nr) = W;
    z_identity_ = false;
    return;
  }
  Zt_.topLeftCorner(n_, nr).noalias() = Z_.leftCols(r) * W;
  Z_.leftCols(nr) = Zt_.topLeftCorner(n_, nr);
}

bool HierarchicalQp::EliminateHardEqualities(int p, int& r) {
  // Stack the hard equality rows, M = A_h Z, rhs = b_h - A_h x.
  int m = 0;
  for (int id : levels_[p].tasks) {
    const HqpTask& t = tasks_[id];
    if (!t.spec().hard_equalities || t.m_eq() == 0) continue;
    Abar_.middleRows(m, t.m_eq()) = t.A();
    bbar_.segment(m, t.m_eq()) = t.b();
    m += t.m_eq();
  }
  if (m == 0) return true;
  auto x = result_.x.head(n_);
  res_.head(m) = bbar_.head(m);
  res_.head(m).noalias() -= Abar_.topRows(m) * x;
  const double scale = 1.0 + res_.head(m).lpNorm<Eigen::Infinity>();
  if (r == 0) return res_.head(m).lpNorm<Eigen::Infinity>() <= 1e-9 * scale;
  if (z_identity_) {
    M_.topLeftCorner(m, r) = Abar_.topRows(m);
  } else {
    M_.topLeftCorner(m, r).noalias() = Abar_.topRows(m) * Z_.leftCols(r);
  }
  const int k = FactorRows(m, r);
  // M = P R' Q'  ->  R(0:k,0:k)' w = (P' rhs)(0:k), minimum-norm z_p = Q [w; 0].
  for (int j = 0; j < k; ++j) {
    double sum = res_(perm_(j));
    for (int i = 0; i < j; ++i) sum -= Mt_(i, j) * zp_(i);
    zp_(j) = sum / Mt_(j, j);
  }
  for (int j = k; j < m; ++j) {  // dependent rows must be consistent
    double sum = 0.0;
    for (int i = 0; i < k; ++i) sum += Mt_(i, j) * zp_(i);
    if (std::abs(sum - res_(perm_(j))) > 1e-9 * scale) return false;
  }
  zp_.segment(k, r - k).setZero();
  for (int j = k - 1; j >= 0; --j) {
    const auto v = V_.col(j).segment(0, r - j);
    auto seg = zp_.segment(j, r - j);
    seg -= (tau_(j) * v.dot(seg)) * v;
  }
  if (z_identity_) {
    x += zp_.head(r);
  } else {
    x.noalias() += Z_.leftCols(r) * zp_.head(r);
  }
  ShrinkNullSpace(k, r);
  r -= k;
  return true;
}

QpStatus HierarchicalQp::SolveHierarchical() {
  const int n = n_;
  auto x = result_.x.head(n);
  x.setZero();
  Z_.setIdentity();
  z_identity_ = true;
  int r = n;
  int nh = 0;  // inherited inequality rows in Chi_, dhi_
  const double tol = settings_.inherited_slack_tol;
  for (int p = 0; p < num_levels(); ++p) {
    const Level& level = levels_[p];
    if (!EliminateHardEqualities(p, r)) {
      result_.failed_level = p;
      return QpStatus::Infeasible;
    }
    // Stack the weighted (soft) equality parts: Abar = [sqrt(w_t) A_t], bbar = [sqrt(w_t) b_t].
    int m = 0, s = 0, h = 0;
    for (int id : level.tasks) {
      const HqpTask& t = tasks_[id];
      (t.spec().hard_inequalities ? h : s) += t.m_in();
      if (t.spec().hard_equalities) continue;
      const double sw = std::sqrt(t.weight);
      Abar_.middleRows(m, t.m_eq()) = sw * t.A();
      bbar_.segment(m, t.m_eq()) = sw * t.b();
      m += t.m_eq();
    }
    const int nv = r + s;
    const int nin = s + h + nh;
    if (r > 0 && z_identity_) {
      M_.topLeftCorner(m, r) = Abar_.topRows(m);
    } else if (r > 0) {
      M_.topLeftCorner(m, r).noalias() = Abar_.topRows(m) * Z_.leftCols(r);
    }
    if (r > 0) {
      // QP in y = (z, w): H = [M'M + eps I, 0; 0, W], g = [M'(Abar x - bbar); 0].
      Hq_.topLeftCorner(nv, nv).setZero();
      Hq_.topLeftCorner(r, r).noalias() = M_.topLeftCorner(m, r).transpose() * M_.topLeftCorner(m, r);
      Hq_.topLeftCorner(r, r).diagonal().array() += settings_.regularization;
      res_.head(m).noalias() = Abar_.topRows(m) * x;
      res_.head(m) -= bbar_.head(m);
      gq_.head(nv).setZero();
      gq_.head(r).noalias() = M_.topLeftCorner(m, r).transpose() * res_.head(m);
      // Inequalities (upper-bound form): soft [C Z, -I] y <= d - C x; hard [C Z, 0]; inherited [C_k Z, 0].
      Cq_.topLeftCorner(nin, nv).setZero();
      int row = 0, slack = 0;
      for (int id : level.tasks) {
        const HqpTask& t = tasks_[id];
        if (t.m_in() == 0) continue;
        const bool soft = !t.spec().hard_inequalities;
        if (soft) Hq_.diagonal().segment(r + slack, t.m_in()).setConstant(t.weight);
        if (z_identity_) {
          Cq_.block(row, 0, t.m_in(), r) = t.C();
        } else {
          Cq_.block(row, 0, t.m_in(), r).noalias() = t.C() * Z_.leftCols(r);
        }
        ubq_.segment(row, t.m_in()) = t.d();
        ubq_.segment(row, t.m_in()).noalias() -= t.C() * x;
        if (soft) {
          for (int i = 0; i < t.m_in(); ++i) Cq_(row + i, r + slack + i) = -1.0;
          slack += t.m_in();
        }
        row += t.m_in();
      }
      if (nh > 0) {
        if (z_identity_) {
          Cq_.block(row, 0, nh, r) = Chi_.topRows(nh);
        } else {
          Cq_.block(row, 0, nh, r).noalias() = Chi_.topRows(nh) * Z_.leftCols(r);
        }
        ubq_.segment(row, nh) = dhi_.head(nh);
        ubq_.segment(row, nh).noalias() -= Chi_.topRows(nh) * x;
        // x_{p-1} satisfies the inherited rows up to the previous QPs' tolerance: never start infeasible
        // (z = 0 stays feasible, so round-off cannot make a lower level infeasible).
        ubq_.segment(row, nh) = ubq_.segment(row, nh).cwiseMax(0.0);
      }
      lbq_.head(nin).setConstant(-kInf);
      QpSolver& qp = *level_solvers_[p];
      const QpStatus st = qp.Solve(Hq_.topLeftCorner(nv, nv), gq_.head(nv), Aq_.topLeftCorner(0, nv),
                                   bq_.head(0), Cq_.topLeftCorner(nin, nv), lbq_.head(nin), ubq_.head(nin));
      result_.iterations += qp.result().iterations;
      result_.variables = std::max(result_.variables, nv);
      if (st != QpStatus::Optimal) {
        result_.failed_level = p;
        return st;
      }
      if (z_identity_) {
        x += qp.result().x.head(r);
      } else {
        x.noalias() += Z_.leftCols(r) * qp.result().x.head(r);
      }
    }
    // Inherit this level's inequalities with the slacks it reached: C x <= max(d, C x_p) + margin, so x_p itself
    // stays feasible for the next levels (no round-off infeasibility).
    const bool solved_by_qp = r > 0;
    for (int id : level.tasks) {
      const HqpTask& t = tasks_[id];
      for (int i = 0; i < t.m_in(); ++i) {
        const double cx = t.C().row(i).dot(x);
        const double d = t.d()(i);
        if (t.spec().hard_inequalities && !solved_by_qp &&
            cx - d > settings_.qp.feasibility_tol * std::max(1.0, t.C().row(i).norm()) * (1.0 + std::abs(d))) {
          result_.failed_level = p;  // x is fixed (no freedom left) and violates a hard row
          return QpStatus::Infeasible;
        }
        const double bound = std::max(d, cx);
        // Margin: 10x what a later level's QP may violate (feasibility_tol * |row|), plus a relative term.
        const double row_norm = t.C().row(i).norm();
        Chi_.row(nh) = t.C().row(i);
        dhi_(nh) = bound + 10.0 * settings_.qp.feasibility_tol * row_norm + tol * (1.0 + std::abs(bound));
        ++nh;
      }
    }
    r = UpdateNullSpace(m, r);
    result_.null_dim(p) = r;
  }
  return QpStatus::Optimal;
}

QpStatus HierarchicalQp::SolveWeighted() {
  const int n = n_;
  const bool hard0 = settings_.hard_first_level_in_weighted;
  // Count slack variables and rows.
  int s = 0, meq = 0, nin = 0;
  for (int p = 0; p < num_levels(); ++p) {
    for (int id : levels_[p].tasks) {
      const HqpTask& t = tasks_[id];
      const bool hard = t.spec().hard_inequalities || (hard0 && p == 0);
      if (!hard) s += t.m_in();
      if ((hard0 && p == 0) || t.spec().hard_equalities) meq += t.m_eq();
      nin += t.m_in();
    }
  }
  const int nv = n + s;
  Hq_.topLeftCorner(nv, nv).setZero();
  gq_.head(nv).setZero();
  Aq_.topLeftCorner(meq, nv).setZero();
  Cq_.topLeftCorner(nin, nv).setZero();
  int eq = 0, row = 0, slack = 0;
  for (int p = 0; p < num_levels(); ++p) {
    for (int id : levels_[p].tasks) {
      const HqpTask& t = tasks_[id];
      const bool constraint_level = hard0 && p == 0;
      if (constraint_level || t.spec().hard_equalities) {
        Aq_.block(eq, 0, t.m_eq(), n) = t.A();
        bq_.segment(eq, t.m_eq()) = t.b();
        eq += t.m_eq();
      } else if (t.m_eq() > 0) {
        Hq_.topLeftCorner(n, n).noalias() += t.weight * (t.A().transpose() * t.A());
        gq_.head(n).noalias() -= t.weight * (t.A().transpose() * t.b());
      }
      if (t.m_in() == 0) continue;
      const bool hard = t.spec().hard_inequalities || constraint_level;
      Cq_.block(row, 0, t.m_in(), n) = t.C();
      ubq_.segment(row, t.m_in()) = t.d();
      if (!hard) {
        Hq_.diagonal().segment(n + slack, t.m_in()).setConstant(t.weight);
        for (int i = 0; i < t.m_in(); ++i) Cq_(row + i, n + slack + i) = -1.0;
        slack += t.m_in();
      }
      row += t.m_in();
    }
  }
  Hq_.topLeftCorner(n, n).diagonal().array() += settings_.regularization;
  lbq_.head(nin).setConstant(-kInf);
  QpSolver& qp = *weighted_solver_;
  const QpStatus st = qp.Solve(Hq_.topLeftCorner(nv, nv), gq_.head(nv), Aq_.topLeftCorner(meq, nv), bq_.head(meq),
                               Cq_.topLeftCorner(nin, nv), lbq_.head(nin), ubq_.head(nin));
  result_.iterations = qp.result().iterations;
  result_.variables = nv;
  result_.x.head(n) = qp.result().x.head(n);
  if (st != QpStatus::Optimal) result_.failed_level = 0;
  return st;
}

}  // namespace alma::wbc
