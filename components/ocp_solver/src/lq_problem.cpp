#include "alma/ocp_solver/lq_problem.hpp"

#include <random>
#include <stdexcept>
#include <string>

namespace alma::ocp {

LqProblem::LqProblem(std::vector<Stage> stages, MatrixXd Qf, VectorXd qf, int max_workers)
    : stages_(std::move(stages)), Qf_(std::move(Qf)), qf_(std::move(qf)) {
  if (stages_.empty()) throw std::invalid_argument("LqProblem: need at least one stage");
  const int nx = static_cast<int>(stages_[0].A.rows());
  const int nu = static_cast<int>(stages_[0].B.cols());
  dims_.nx = nx;
  dims_.nu = nu;
  dims_.nodes = static_cast<int>(stages_.size());
  for (size_t k = 0; k < stages_.size(); ++k) {
    const Stage& s = stages_[k];
    const int m = static_cast<int>(s.e.size());
    auto bad = [&](const char* what) {
      throw std::invalid_argument("LqProblem: stage " + std::to_string(k) + ": " + what);
    };
    if (s.A.rows() != nx || s.A.cols() != nx) bad("A must be nx x nx");
    if (s.B.rows() != nx || s.B.cols() != nu) bad("B must be nx x nu");
    if (s.c.size() != nx) bad("c must have nx entries");
    if (s.Q.rows() != nx || s.Q.cols() != nx) bad("Q must be nx x nx");
    if (s.R.rows() != nu || s.R.cols() != nu) bad("R must be nu x nu");
    if (s.P.rows() != nu || s.P.cols() != nx) bad("P must be nu x nx");
    if (s.q.size() != nx || s.r.size() != nu) bad("q, r must have nx, nu entries");
    if (s.C.rows() != m || s.C.cols() != nx || s.D.rows() != m || s.D.cols() != nu) bad("C, D must be m x nx, m x nu");
    if (m > nu) bad("more equalities than inputs");
    dims_.max_equalities = std::max(dims_.max_equalities, m);
  }
  if (Qf_.rows() != nx || Qf_.cols() != nx || qf_.size() != nx) throw std::invalid_argument("LqProblem: Qf, qf sizes");
  if (max_workers < 1) throw std::invalid_argument("LqProblem: max_workers must be >= 1");
  scratch_x_.assign(max_workers, VectorXd::Zero(nx));
  scratch_u_.assign(max_workers, VectorXd::Zero(nu));
}

LqProblem LqProblem::Random(int nx, int nu, int nodes, int num_equalities, unsigned seed, int max_workers) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto randn = [&](int r, int c) {
    MatrixXd m(r, c);
    for (int j = 0; j < c; ++j)
      for (int i = 0; i < r; ++i) m(i, j) = normal(rng);
    return m;
  };
  std::vector<Stage> stages(nodes);
  for (auto& s : stages) {
    s.A = MatrixXd::Identity(nx, nx) + 0.1 / std::sqrt(double(nx)) * randn(nx, nx);
    s.B = 0.1 * randn(nx, nu);
    s.c = 0.01 * randn(nx, 1);
    const MatrixXd L = randn(nx + nu, nx + nu);
    const MatrixXd H = L * L.transpose() / double(nx + nu) + 0.1 * MatrixXd::Identity(nx + nu, nx + nu);
    s.Q = H.topLeftCorner(nx, nx);
    s.R = H.bottomRightCorner(nu, nu);
    s.P = H.bottomLeftCorner(nu, nx);
    s.q = randn(nx, 1);
    s.r = randn(nu, 1);
    s.C = randn(num_equalities, nx);
    s.D = randn(num_equalities, nu);
    s.e = randn(num_equalities, 1);
  }
  const MatrixXd L = randn(nx, nx);
  MatrixXd Qf = L * L.transpose() / double(nx) + MatrixXd::Identity(nx, nx);
  VectorXd qf = randn(nx, 1);
  return LqProblem(std::move(stages), std::move(Qf), std::move(qf), max_workers);
}

bool LqProblem::EvaluateStage(int k, const VectorXd& x, const VectorXd& u, int worker, StageValues& out) {
  if (worker < 0 || worker >= static_cast<int>(scratch_x_.size())) return false;
  const Stage& s = stages_[k];
  VectorXd& tx = scratch_x_[worker];
  VectorXd& tu = scratch_u_[worker];
  out.x_next = s.c;
  out.x_next.noalias() += s.A * x;
  out.x_next.noalias() += s.B * u;
  tx.noalias() = s.Q * x;
  tu.noalias() = s.R * u;
  tu.noalias() += 2.0 * s.P * x;
  out.cost = 0.5 * x.dot(tx) + 0.5 * u.dot(tu) + s.q.dot(x) + s.r.dot(u);
  const int m = static_cast<int>(s.e.size());
  out.num_equalities = m;
  out.num_inequalities = 0;
  if (m > 0) {
    auto g = out.g.head(m);
    g = s.e;
    g.noalias() += s.C * x;
    g.noalias() += s.D * u;
  }
  return true;
}

bool LqProblem::LinearizeStage(int k, const VectorXd& x, const VectorXd& u, int worker, StageApproximation& out) {
  if (!EvaluateStage(k, x, u, worker, out)) return false;
  const Stage& s = stages_[k];
  out.A = s.A;
  out.B = s.B;
  out.Q = s.Q;
  out.R = s.R;
  out.P = s.P;
  out.q = s.q;
  out.q.noalias() += s.Q * x;
  out.q.noalias() += s.P.transpose() * u;
  out.r = s.r;
  out.r.noalias() += s.R * u;
  out.r.noalias() += s.P * x;
  const int m = static_cast<int>(s.e.size());
  if (m > 0) {
    out.C.topRows(m) = s.C;
    out.D.topRows(m) = s.D;
  }
  return true;
}

bool LqProblem::EvaluateTerminal(const VectorXd& x, int worker, TerminalValues& out) {
  if (worker < 0 || worker >= static_cast<int>(scratch_x_.size())) return false;
  VectorXd& tx = scratch_x_[worker];
  tx.noalias() = Qf_ * x;
  out.cost = 0.5 * x.dot(tx) + qf_.dot(x);
  out.num_inequalities = 0;
  return true;
}

bool LqProblem::LinearizeTerminal(const VectorXd& x, int worker, TerminalApproximation& out) {
  if (!EvaluateTerminal(x, worker, out)) return false;
  out.Q = Qf_;
  out.q = qf_;
  out.q.noalias() += Qf_ * x;
  return true;
}

}  // namespace alma::ocp
