#pragma once
// Hierarchical QP (strict task priorities) after Bellicoso et al. 2016 (thesis sec. 2.4, refs [20, 21]).
//
// A stack of tasks T_t = {A_t x = b_t (least squares), C_t x <= d_t}, each at an integer priority (0 highest).
// Tasks sharing a priority form one level and are weighted against each other (weight w_t). Level p solves
//
//   min_{z, w}  0.5 sum_t w_t (|A_t (x_{p-1} + Z_{p-1} z) - b_t|^2 + |w_t|^2) + 0.5 eps |z|^2
//   s.t.        C_t (x_{p-1} + Z_{p-1} z) - d_t <= w_t           (soft inequalities of level p)
//               C_t (x_{p-1} + Z_{p-1} z) <= d_t                 (hard inequalities of level p)
//               C_k (x_{p-1} + Z_{p-1} z) <= d_k + w_k*          (every inequality of the levels k < p)
//
// then x_p = x_{p-1} + Z_{p-1} z*, and Z_p spans the null space of all equality parts of levels <= p
// (Z_p = Z_{p-1} N(A_p Z_{p-1}), column-pivoted Householder QR). A lower level can therefore change neither the
// equality residuals nor the inequality slacks that a higher level reached. x_{-1} = 0, Z_{-1} = I.
//
// Weighted mode (comparison): one QP over (x, w) with the sum of all weighted task costs; the priority-0 tasks
// become hard constraints (A_0 x = b_0, C_0 x <= d_0) when HqpSettings::hard_first_level_in_weighted is set.
//
// Real-time contract: all buffers are sized in the constructor from the task capacities; filling the tasks and
// Solve() allocate nothing and never throw.
#include "alma/wbc/qp_solver.hpp"

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace alma::wbc {

struct HqpTaskSpec {
  std::string name;
  int priority = 0;                ///< 0 is the highest priority
  int max_eq = 0;                  ///< capacity of the equality part (rows of A)
  int max_in = 0;                  ///< capacity of the inequality part (rows of C)
  double weight = 1.0;             ///< weight within its level (and in the weighted mode), > 0
  bool hard_inequalities = false;  ///< true: C x <= d without slack (infeasible -> the level fails)
  /// true: A x = b is a constraint, eliminated before the level's QP (x += Z z_p, Z <- Z N(A Z)); an
  /// inconsistent system fails the level (Infeasible). Cheaper and exact when the rows are consistent.
  bool hard_equalities = false;
};

/// Data of one task, rewritten every control cycle: A (m_eq x n), b (m_eq), C (m_in x n), d (m_in).
class HqpTask {
 public:
  HqpTask(const HqpTaskSpec& spec, int n);
  /// Active sizes (<= capacity). Returns false (and marks the task invalid for Solve) beyond the capacity.
  bool SetSizes(int m_eq, int m_in);
  Eigen::Block<Eigen::MatrixXd> A() { return A_.topRows(m_eq_); }
  Eigen::VectorBlock<Eigen::VectorXd> b() { return b_.head(m_eq_); }
  Eigen::Block<Eigen::MatrixXd> C() { return C_.topRows(m_in_); }
  Eigen::VectorBlock<Eigen::VectorXd> d() { return d_.head(m_in_); }
  const Eigen::Block<const Eigen::MatrixXd> A() const { return A_.topRows(m_eq_); }
  const Eigen::VectorBlock<const Eigen::VectorXd> b() const { return b_.head(m_eq_); }
  const Eigen::Block<const Eigen::MatrixXd> C() const { return C_.topRows(m_in_); }
  const Eigen::VectorBlock<const Eigen::VectorXd> d() const { return d_.head(m_in_); }
  int m_eq() const { return m_eq_; }
  int m_in() const { return m_in_; }
  bool valid() const { return valid_; }
  double weight = 1.0;  ///< may be changed between solves (> 0)
  const HqpTaskSpec& spec() const { return spec_; }

 private:
  HqpTaskSpec spec_;
  Eigen::MatrixXd A_, C_;
  Eigen::VectorXd b_, d_;
  int m_eq_ = 0, m_in_ = 0;
  bool valid_ = true;
};

enum class HqpMode { Hierarchical, Weighted };

struct HqpSettings {
  double regularization = 1e-8;         ///< eps on z (hierarchical) or x (weighted): strict convexity
  double rank_tol = 1e-9;               ///< relative pivot size for the null-space rank decision
  double inherited_slack_tol = 1e-9;    ///< added to the inherited bounds d_k + w_k* (round-off margin)
  bool hard_first_level_in_weighted = true;
  QpSettings qp;                        ///< settings of every level QP (warm_start on by default)
  HqpSettings() { qp.warm_start = true; }
};

struct HqpResult {
  QpStatus status = QpStatus::InvalidInput;
  int failed_level = -1;       ///< level index (0-based, in priority order) that did not solve, or -1
  int invalid_task = -1;       ///< task index with bad sizes or non-finite data, or -1
  int iterations = 0;          ///< active-set iterations summed over the levels
  int variables = 0;           ///< largest level-QP size solved (z + slacks, or x + slacks)
  Eigen::VectorXd x;           ///< solution (n)
  Eigen::VectorXd level_cost;  ///< per level: 0.5 sum_t w_t (|A_t x_p - b_t|^2 + |w_t*|^2) at its optimum
  Eigen::VectorXi null_dim;    ///< per level: dim of the null space left after the level
};

class HierarchicalQp {
 public:
  /// n: decision variables. Throws std::invalid_argument on n <= 0, empty stack, negative capacities,
  /// non-positive weights or duplicate names.
  HierarchicalQp(int n, const std::vector<HqpTaskSpec>& tasks, const HqpSettings& settings = {});
  ~HierarchicalQp();
  HierarchicalQp(HierarchicalQp&&) noexcept;
  HierarchicalQp& operator=(HierarchicalQp&&) noexcept;

  HqpTask& task(int i) { return tasks_[i]; }
  const HqpTask& task(int i) const { return tasks_[i]; }
  /// Index of the task with this name; throws std::invalid_argument naming it if absent.
  int TaskIndex(const std::string& name) const;
  int num_tasks() const { return static_cast<int>(tasks_.size()); }
  int num_levels() const { return static_cast<int>(levels_.size()); }
  int n() const { return n_; }

  /// Solves the stack (allocation-free, never throws). Returns result().status.
  QpStatus Solve(HqpMode mode = HqpMode::Hierarchical);
  const HqpResult& result() const { return result_; }
  HqpSettings& settings() { return settings_; }

 private:
  struct Level {
    std::vector<int> tasks;
    int max_eq = 0, max_soft = 0, max_hard = 0, max_in_before = 0;
  };
  QpStatus SolveHierarchical();
  QpStatus SolveWeighted();
  bool CheckTasks();
  int FactorRows(int m, int r);            // pivoted QR of Mt_ = M_(0:m, 0:r)': rank k, reflectors, perm_
  void ShrinkNullSpace(int k, int r);      // Z <- Z H_0 .. H_{k-1}, keep the last r - k columns
  int UpdateNullSpace(int m, int r) { return (ShrinkNullSpace(FactorRows(m, r), r), r - rank_); }
  bool EliminateHardEqualities(int level, int& r);  // x += Z z_p, Z <- Z N(A_h Z); false if inconsistent

  int n_;
  HqpSettings settings_;
  std::vector<HqpTask> tasks_;
  std::vector<Level> levels_;
  std::vector<std::unique_ptr<QpSolver>> level_solvers_;
  std::unique_ptr<QpSolver> weighted_solver_;
  HqpResult result_;

  // Workspace.
  Eigen::MatrixXd Z_, Zt_, W_, Abar_, M_, Mt_, V_, Hq_, Aq_, Cq_, Chi_;
  bool z_identity_ = true;  ///< Z is still I (first levels): products with Z are copies
  Eigen::VectorXd bbar_, tau_, wtmp_, zp_, gq_, bq_, lbq_, ubq_, dhi_, res_;
  Eigen::VectorXi perm_;
  int rank_ = 0;
};

}  // namespace alma::wbc
