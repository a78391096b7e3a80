#pragma once
// A time-varying linear-quadratic problem, the special case of (2.1) that one SLQ iteration solves exactly:
//   x_{k+1} = A_k x_k + B_k u_k + c_k
//   l_k     = 0.5 x'Q_k x + 0.5 u'R_k u + u'P_k x + q_k'x + r_k'u
//   e_k + C_k x_k + D_k u_k = 0       (m_k <= nu rows, D_k full row rank)
//   Phi_f   = 0.5 x'Q_f x + q_f'x
// Used by the tests (against a dense KKT solve) and by `alma bench lq`.
#include "alma/ocp_solver/problem.hpp"

#include <vector>

namespace alma::ocp {

class LqProblem final : public Problem {
 public:
  struct Stage {
    MatrixXd A, B;  ///< nx x nx, nx x nu
    VectorXd c;     ///< nx
    MatrixXd Q, R, P;
    VectorXd q, r;
    MatrixXd C, D;  ///< m_k x nx, m_k x nu
    VectorXd e;     ///< m_k
  };
  /// Throws std::invalid_argument on inconsistent sizes. `max_workers`: scratch for that many solver threads.
  LqProblem(std::vector<Stage> stages, MatrixXd Qf, VectorXd qf, int max_workers = 8);

  /// Random, seeded problem: A = I + small random ("stable-ish"), SPD joint stage Hessian [Q P'; P R],
  /// SPD Q_f, `num_equalities` random equalities per stage (0 = unconstrained).
  static LqProblem Random(int nx, int nu, int nodes, int num_equalities, unsigned seed, int max_workers = 8);

  const std::vector<Stage>& Stages() const { return stages_; }
  const MatrixXd& Qf() const { return Qf_; }
  const VectorXd& qf() const { return qf_; }

  ProblemDimensions Dimensions() const override { return dims_; }
  bool EvaluateStage(int k, const VectorXd& x, const VectorXd& u, int worker, StageValues& out) override;
  bool LinearizeStage(int k, const VectorXd& x, const VectorXd& u, int worker, StageApproximation& out) override;
  bool EvaluateTerminal(const VectorXd& x, int worker, TerminalValues& out) override;
  bool LinearizeTerminal(const VectorXd& x, int worker, TerminalApproximation& out) override;

 private:
  std::vector<Stage> stages_;
  MatrixXd Qf_;
  VectorXd qf_;
  ProblemDimensions dims_;
  std::vector<VectorXd> scratch_x_, scratch_u_;  // per worker: no allocation in the evaluations
};

}  // namespace alma::ocp
