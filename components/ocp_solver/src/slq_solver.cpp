// Constrained discrete-time SLQ (iLQR family) for the OCP (2.1); see slq_solver.hpp and docs/solver.md.
#include "alma/ocp_solver/slq_solver.hpp"

#include "alma/ocp_solver/penalty.hpp"
#include "worker_pool.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace alma::ocp {

const char* ToString(SolveStatus status) {
  switch (status) {
    case SolveStatus::kConverged: return "converged";
    case SolveStatus::kMaxIterations: return "max_iterations";
    case SolveStatus::kRealTimeIterationDone: return "real_time_iteration_done";
    case SolveStatus::kLineSearchFailed: return "line_search_failed";
    case SolveStatus::kNumericalFailure: return "numerical_failure";
    case SolveStatus::kInvalidInput: return "invalid_input";
  }
  return "unknown";
}

namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

/// All entries finite: 0 * x is 0 for finite x and NaN for inf/NaN (a vectorised sum, unlike allFinite()).
template <class Derived>
bool Finite(const Eigen::DenseBase<Derived>& m) {
  return !std::isnan((m.derived().array() * 0.0).sum());
}

[[noreturn]] void Fail(const std::string& what) { throw std::invalid_argument("alma::ocp::SlqSolver: " + what); }

void ValidateSettings(const SolverSettings& s) {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) Fail(std::string("SolverSettings.") + name + " must be > 0 and finite");
  };
  if (s.max_iterations < 1) Fail("SolverSettings.max_iterations must be >= 1");
  if (s.rti_iterations < 1) Fail("SolverSettings.rti_iterations must be >= 1");
  if (s.threads < 1 || s.threads > 256) Fail("SolverSettings.threads must be in [1, 256]");
  positive(s.cost_tolerance, "cost_tolerance");
  positive(s.constraint_tolerance, "constraint_tolerance");
  positive(s.barrier_mu, "barrier_mu");
  positive(s.barrier_delta, "barrier_delta");
  positive(s.al_penalty, "al_penalty");
  if (!(s.al_penalty_growth >= 1.0)) Fail("SolverSettings.al_penalty_growth must be >= 1");
  if (!(s.equality_merit_penalty >= 0.0)) Fail("SolverSettings.equality_merit_penalty must be >= 0");
  if (!(s.min_step > 0.0 && s.min_step <= 1.0)) Fail("SolverSettings.min_step must be in (0, 1]");
  if (!(s.armijo >= 0.0 && s.armijo < 1.0)) Fail("SolverSettings.armijo must be in [0, 1)");
  if (!(s.regularization >= 0.0)) Fail("SolverSettings.regularization must be >= 0");
  if (!(s.max_regularization >= s.regularization)) Fail("SolverSettings.max_regularization must be >= regularization");
}

/// Sum of the merit pieces of one node.
struct NodeMerit {
  double cost = 0, penalty = 0, eq_l1 = 0, eq_max = 0, ineq_max = 0;
  void Add(const NodeMerit& o) {
    cost += o.cost;
    penalty += o.penalty;
    eq_l1 += o.eq_l1;
    eq_max = std::max(eq_max, o.eq_max);
    ineq_max = std::max(ineq_max, o.ineq_max);
  }
};

/// One line-search trial (one per worker slot).
struct Trial {
  std::vector<VectorXd> x, u;
  std::vector<StageValues> values;
  TerminalValues terminal;
  VectorXd dx;
  double alpha = 1.0;
  double feedback_scale = 1.0;  ///< beta of u = u_nom + alpha k + beta K dx (1; alpha in the fallback trials)
  bool ok = false;
  NodeMerit merit_parts;
  double merit = 0;
};

/// Per-worker scratch for the penalty terms.
struct WorkerScratch {
  VectorXd w, c;     // d1, d2 of the penalties
  MatrixXd HxS, HuS; // diag(c) Hx, diag(c) Hu
};

enum NodeStatus { kNodeOk = 0, kNodeNumerical = 1, kNodeInvalid = 2 };

constexpr double kAlInnerTolerance = 1e-3;  // relative merit change that ends an inner AL loop
constexpr double kMaxAlPenalty = 1e8;
constexpr double kAlPenaltyRange = 100.0;  // rho grows to at most 100 al_penalty within one Solve()
// From an infeasible nominal the best trial is taken when no step passes Armijo, but not a diverged rollout:
// its merit must stay below this factor times max(1, |nominal merit|) (seen: 2.5e5 -> 1e28 in the ball throw).
constexpr double kInfeasibleMeritGrowth = 100.0;

}  // namespace

struct SlqSolver::Impl {
  Problem& problem;
  SolverSettings settings;
  ProblemDimensions dims;
  int nx, nu, N, me, mi, mt;
  internal::WorkerPool pool;

  // Nominal trajectory and its LQ approximation (with penalty terms added).
  std::vector<VectorXd> x_nom, u_nom, defect;
  std::vector<StageApproximation> approx;
  TerminalApproximation terminal;
  std::vector<int> node_status;
  std::vector<NodeMerit> node_merit;  // N + 1
  NodeMerit nominal_parts;
  double nominal_merit = 0, nominal_defect_l1 = 0;
  bool nominal_infeasible = false;

  // Policy.
  std::vector<MatrixXd> K;
  std::vector<VectorXd> kff;
  double dV1 = 0, dV2 = 0;

  // Equality condensation per stage (computed in the parallel LQ phase, independent of S and reg):
  // Gauss-Jordan elimination with complete pivoting of e + C dx + D du = 0 picks m pivot inputs P and
  // leaves p = nu - m free inputs F = z: du_P = Yx dx + y - M z, du_F = z, i.e. du = T dx + t + Nt z with
  // Nt = [-M; I] (a non-orthonormal null-space basis of D). The stage becomes an unconstrained LQ stage
  // in (dx, z): Ab = A + B_P Yx, Bb = B Nt, cb = d + B_P y, Qb, Rb = Nt^T R Nt, Pb, qb, rb.
  struct Condensed {
    int m = 0, dropped = 0, pc = 0;  // pc: free inputs coupled to the pivots (M columns not zero)
    std::vector<int> perm;  // nu: pivot inputs first, then the coupled free ones, then the decoupled ones
    MatrixXd M, Yx, Ab, Bb, Qb, Rb, Pb, NtN;
    MatrixXd MtYx, Gx;  // M'Yx (p x nx) and T'P_null T = (M'Yx)'(Nt'Nt)^{-1}(M'Yx) for the regularisation
    VectorXd y, qb, rb, cb, Mty;
  };
  std::vector<Condensed> cond;
  struct CondenseScratch {
    MatrixXd Gt;           // (nu + nx + 1) x me: [D C e]^T, one equality per column
    MatrixXd Bp, Rp, Pp, Z, W, E, X, L;
    VectorXd rp, zy;
    std::vector<int> rows, pivot_row, is_pivot, dropped;
  };
  std::vector<CondenseScratch> cscratch;

  // Backward-pass workspace.
  MatrixXd S, SA, SB, Qxx, Qzx, Qzz, St, Kz, KP, Wz;
  VectorXd s, sd, sd0, qx, qz, kz, kP, Bk, tu, tz;

  // Line search.
  std::vector<Trial> trials;
  std::vector<double> alphas;
  std::vector<WorkerScratch> scratch;

  // Augmented Lagrangian multipliers (per stage, terminal) and their backup.
  std::vector<VectorXd> lambda, lambda_backup;
  VectorXd lambda_terminal, lambda_terminal_backup;
  double rho = 10.0;

  Trajectory solution;
  bool rollout_pending = true;  // no guess yet: roll out u from x0
  SolveResult result;
  double reg = 0;
  VectorXd x0;

  Impl(Problem& p, const SolverSettings& s)
      : problem(p), settings(s), dims(p.Dimensions()), nx(dims.nx), nu(dims.nu), N(dims.nodes),
        me(dims.max_equalities), mi(dims.max_inequalities), mt(dims.max_terminal_inequalities),
        pool(s.threads) {}

  void Allocate();
  void CopyIn();
  bool RunLq();
  void AddPenalty(int rows, const VectorXd& h, const double* lam, const MatrixXd& Hx, const MatrixXd* Hu,
                  VectorXd& q, VectorXd* r, MatrixXd& Q, MatrixXd* R, MatrixXd* P, WorkerScratch& ws) const;
  NodeMerit StageMerit(const StageValues& v, int k) const;
  NodeMerit TerminalMerit(const TerminalValues& v) const;
  /// l1 exact-penalty merit (exact for equality_merit_penalty > max |multiplier|).
  double Merit(const NodeMerit& m, double defect_l1) const {
    return m.cost + m.penalty + settings.equality_merit_penalty * (m.eq_l1 + defect_l1);
  }
  bool CheckStage(const StageValues& v) const;
  int Backward();  // 0 ok, 1 indefinite, 2 numerical
  /// Equality condensation of stage k (called from the LQ phase on `worker`); adds the penalty of
  /// dependent rows to the stage cost. No allocation.
  void Condense(int k, int worker);
  int dropped_rows = 0;
  void RunTrial(Trial& t, int worker, bool feedforward);
  int LineSearch();  // index of the accepted trial or -1
  int LineSearchWithFeedback(bool scaled_feedback);
  int rollouts = 0;  // of the last line search
  double ExpectedDecrease(double alpha) const {
    // LQ model of the cost change plus the first-order decrease alpha * rho_eq * |g|_1 of the l1 term
    // (the linearised equalities and defects shrink by (1 - alpha) along the step).
    const double e = -(alpha * dV1 + 0.5 * alpha * alpha * dV2) +
                     alpha * settings.equality_merit_penalty * (nominal_parts.eq_l1 + nominal_defect_l1);
    return e > 0.0 ? e : 0.0;
  }
  void Accept(Trial& t);
  /// Step acceptance: Armijo on the exact-penalty merit (cost + penalties + rho_eq (|g|_1 + |defects|_1)).
  bool Acceptable(const Trial& t) const {
    return t.merit <= nominal_merit - settings.armijo * ExpectedDecrease(t.alpha);
  }
  template <class Stages>
  void UpdateMultipliers(const Stages& stages, const TerminalValues& term);
  const SolveResult& Solve(double t0, const VectorXd& x0_in);
};

void SlqSolver::Impl::Allocate() {
  const int T = settings.threads;
  x_nom.assign(N + 1, VectorXd::Zero(nx));
  u_nom.assign(N, VectorXd::Zero(nu));
  defect.assign(N, VectorXd::Zero(nx));
  StageApproximation a;
  a.x_next = VectorXd::Zero(nx);
  a.g = VectorXd::Zero(me);
  a.h = VectorXd::Zero(mi);
  a.A = MatrixXd::Zero(nx, nx);
  a.B = MatrixXd::Zero(nx, nu);
  a.q = VectorXd::Zero(nx);
  a.r = VectorXd::Zero(nu);
  a.Q = MatrixXd::Zero(nx, nx);
  a.R = MatrixXd::Zero(nu, nu);
  a.P = MatrixXd::Zero(nu, nx);
  a.C = MatrixXd::Zero(me, nx);
  a.D = MatrixXd::Zero(me, nu);
  a.Hx = MatrixXd::Zero(mi, nx);
  a.Hu = MatrixXd::Zero(mi, nu);
  approx.assign(N, a);
  terminal.h = VectorXd::Zero(mt);
  terminal.q = VectorXd::Zero(nx);
  terminal.Q = MatrixXd::Zero(nx, nx);
  terminal.Hx = MatrixXd::Zero(mt, nx);
  node_status.assign(N + 1, kNodeOk);
  node_merit.assign(N + 1, NodeMerit{});

  K.assign(N, MatrixXd::Zero(nu, nx));
  kff.assign(N, VectorXd::Zero(nu));

  S.setZero(nx, nx); SA.setZero(nx, nx); SB.setZero(nx, nu); Qxx.setZero(nx, nx); Qzx.setZero(nu, nx);
  Qzz.setZero(nu, nu); St.setZero(nx, nx); Kz.setZero(nu, nx); Wz.setZero(nu, nx); KP.setZero(std::max(me, 1), nx);
  s.setZero(nx); sd.setZero(nx); sd0.setZero(nx); qx.setZero(nx); qz.setZero(nu); kz.setZero(nu);
  kP.setZero(std::max(me, 1)); Bk.setZero(nx); tu.setZero(nu); tz.setZero(nu);
  Condensed c;
  c.perm.assign(nu, 0);
  c.M.setZero(me, nu);
  c.Yx.setZero(me, nx);
  c.y.setZero(me);
  c.Ab.setZero(nx, nx);
  c.Bb.setZero(nx, nu);
  c.Qb.setZero(nx, nx);
  c.Rb.setZero(nu, nu);
  c.Pb.setZero(nu, nx);
  c.NtN.setZero(nu, nu);
  c.MtYx.setZero(nu, nx);
  c.Gx.setZero(nx, nx);
  c.Mty.setZero(nu);
  c.qb.setZero(nx);
  c.rb.setZero(nu);
  c.cb.setZero(nx);
  cond.assign(N, c);
  cscratch.resize(T);
  for (auto& w : cscratch) {
    w.Gt.setZero(nu + nx + 1, std::max(me, 1));
    w.Bp.setZero(nx, nu);
    w.Rp.setZero(nu, nu);
    w.Pp.setZero(nu, nx);
    w.Z.setZero(nu, nx);
    w.W.setZero(nu, nu);
    w.E.setZero(std::max(me, 1), nx);
    w.X.setZero(nx, nx);
    w.L.setZero(nu, nu);
    w.rp.setZero(nu);
    w.zy.setZero(nu);
    w.rows.assign(std::max(me, 1), 0);
    w.pivot_row.assign(std::max(me, 1), 0);
    w.is_pivot.assign(nu, 0);
    w.dropped.assign(std::max(me, 1), 0);
  }

  StageValues v;
  v.x_next = VectorXd::Zero(nx);
  v.g = VectorXd::Zero(me);
  v.h = VectorXd::Zero(mi);
  trials.resize(T);
  for (auto& t : trials) {
    t.x.assign(N + 1, VectorXd::Zero(nx));
    t.u.assign(N, VectorXd::Zero(nu));
    t.values.assign(N, v);
    t.terminal.h = VectorXd::Zero(mt);
    t.dx = VectorXd::Zero(nx);
  }
  alphas.clear();
  for (double alpha = 1.0; alpha >= settings.min_step * (1.0 - 1e-12); alpha *= 0.5) alphas.push_back(alpha);
  alphas.reserve(64);
  scratch.resize(T);
  const int mm = std::max(mi, mt);
  for (auto& w : scratch) {
    w.w = VectorXd::Zero(mm);
    w.c = VectorXd::Zero(mm);
    w.HxS = MatrixXd::Zero(mm, nx);
    w.HuS = MatrixXd::Zero(mm, nu);
  }
  lambda.assign(N, VectorXd::Zero(mi));
  lambda_backup = lambda;
  lambda_terminal = VectorXd::Zero(mt);
  lambda_terminal_backup = lambda_terminal;

  solution.x.assign(N + 1, VectorXd::Zero(nx));
  solution.u.assign(N, VectorXd::Zero(nu));
  solution.K.assign(N, MatrixXd::Zero(nu, nx));
  result.iteration_timings.reserve(std::max(settings.max_iterations, settings.rti_iterations) + 1);
  x0 = VectorXd::Zero(nx);
}

bool SlqSolver::Impl::CheckStage(const StageValues& v) const {
  if (v.num_equalities < 0 || v.num_equalities > me || v.num_equalities > nu) return false;
  if (v.num_inequalities < 0 || v.num_inequalities > mi) return false;
  return std::isfinite(v.cost) && Finite(v.x_next) && Finite(v.g.head(v.num_equalities)) &&
         Finite(v.h.head(v.num_inequalities));
}

NodeMerit SlqSolver::Impl::StageMerit(const StageValues& v, int k) const {
  NodeMerit m;
  m.cost = v.cost;
  const int ne = v.num_equalities;
  if (ne > 0) {
    m.eq_l1 = v.g.head(ne).lpNorm<1>();
    m.eq_max = v.g.head(ne).cwiseAbs().maxCoeff();
  }
  const bool barrier = settings.inequality_method == InequalityMethod::kRelaxedBarrier;
  for (int i = 0; i < v.num_inequalities; ++i) {
    const double h = v.h[i];
    m.penalty += barrier ? RelaxedBarrier(h, settings.barrier_mu, settings.barrier_delta).value
                         : AugmentedLagrangian(h, lambda[k][i], rho).value;
    m.ineq_max = std::max(m.ineq_max, -h);
  }
  return m;
}

NodeMerit SlqSolver::Impl::TerminalMerit(const TerminalValues& v) const {
  NodeMerit m;
  m.cost = v.cost;
  const bool barrier = settings.inequality_method == InequalityMethod::kRelaxedBarrier;
  for (int i = 0; i < v.num_inequalities; ++i) {
    const double h = v.h[i];
    m.penalty += barrier ? RelaxedBarrier(h, settings.barrier_mu, settings.barrier_delta).value
                         : AugmentedLagrangian(h, lambda_terminal[i], rho).value;
    m.ineq_max = std::max(m.ineq_max, -h);
  }
  return m;
}

// Penalty terms of the inequalities as exact gradient and Gauss-Newton Hessian:
//   q += Hx^T p'(h), Q += Hx^T diag(p''(h)) Hx (and r, R, P with Hu).
void SlqSolver::Impl::AddPenalty(int rows, const VectorXd& h, const double* lam, const MatrixXd& Hx,
                                 const MatrixXd* Hu, VectorXd& q, VectorXd* r, MatrixXd& Q, MatrixXd* R,
                                 MatrixXd* P, WorkerScratch& ws) const {
  if (rows == 0) return;
  const bool barrier = settings.inequality_method == InequalityMethod::kRelaxedBarrier;
  for (int i = 0; i < rows; ++i) {
    const PenaltyValue p = barrier ? RelaxedBarrier(h[i], settings.barrier_mu, settings.barrier_delta)
                                   : AugmentedLagrangian(h[i], lam[i], rho);
    ws.w[i] = p.d1;
    ws.c[i] = p.d2;
  }
  auto w = ws.w.head(rows);
  auto c = ws.c.head(rows);
  auto hx = Hx.topRows(rows);
  auto hxs = ws.HxS.topRows(rows);
  hxs.noalias() = c.asDiagonal() * hx;
  q.noalias() += hx.transpose() * w;
  Q.noalias() += hx.transpose() * hxs;
  if (Hu != nullptr) {
    auto huu = Hu->topRows(rows);
    auto hus = ws.HuS.topRows(rows);
    hus.noalias() = c.asDiagonal() * huu;
    r->noalias() += huu.transpose() * w;
    R->noalias() += huu.transpose() * hus;
    P->noalias() += huu.transpose() * hxs;
  }
}

// LQ approximation at the nominal, in parallel over the N + 1 nodes; merit pieces of the nominal.
bool SlqSolver::Impl::RunLq() {
  auto task = [this](int k, int worker) {
    WorkerScratch& ws = scratch[worker];
    if (k == N) {
      TerminalApproximation& t = terminal;
      t.cost = 0;
      t.num_inequalities = 0;
      t.h.setZero();
      t.q.setZero();
      t.Q.setZero();
      t.Hx.setZero();
      if (!problem.LinearizeTerminal(x_nom[N], worker, t)) {
        node_status[k] = kNodeNumerical;
        return;
      }
      if (t.num_inequalities < 0 || t.num_inequalities > mt) {
        node_status[k] = kNodeInvalid;
        return;
      }
      const int ni = t.num_inequalities;
      if (!(std::isfinite(t.cost) && Finite(t.q) && Finite(t.Q) && Finite(t.h.head(ni)) &&
            Finite(t.Hx.topRows(ni)))) {
        node_status[k] = kNodeNumerical;
        return;
      }
      node_merit[k] = TerminalMerit(t);
      AddPenalty(ni, t.h, lambda_terminal.data(), t.Hx, nullptr, t.q, nullptr, t.Q, nullptr, nullptr, ws);
      node_status[k] = kNodeOk;
      return;
    }
    StageApproximation& a = approx[k];
    a.x_next.setZero();
    a.cost = 0;
    a.num_equalities = 0;
    a.num_inequalities = 0;
    a.g.setZero();
    a.h.setZero();
    a.A.setZero();
    a.B.setZero();
    a.q.setZero();
    a.r.setZero();
    a.Q.setZero();
    a.R.setZero();
    a.P.setZero();
    a.C.setZero();
    a.D.setZero();
    a.Hx.setZero();
    a.Hu.setZero();
    if (!problem.LinearizeStage(k, x_nom[k], u_nom[k], worker, a)) {
      node_status[k] = kNodeNumerical;
      return;
    }
    if (a.num_equalities < 0 || a.num_equalities > me || a.num_equalities > nu || a.num_inequalities < 0 ||
        a.num_inequalities > mi) {
      node_status[k] = kNodeInvalid;
      return;
    }
    const int ne = a.num_equalities, ni = a.num_inequalities;
    if (!(CheckStage(a) && Finite(a.A) && Finite(a.B) && Finite(a.q) && Finite(a.r) &&
          Finite(a.Q) && Finite(a.R) && Finite(a.P) && Finite(a.C.topRows(ne)) &&
          Finite(a.D.topRows(ne)) && Finite(a.Hx.topRows(ni)) && Finite(a.Hu.topRows(ni)))) {
      node_status[k] = kNodeNumerical;
      return;
    }
    defect[k] = a.x_next - x_nom[k + 1];
    node_merit[k] = StageMerit(a, k);
    AddPenalty(ni, a.h, lambda[k].data(), a.Hx, &a.Hu, a.q, &a.r, a.Q, &a.R, &a.P, ws);
    Condense(k, worker);
    node_status[k] = kNodeOk;
  };
  pool.Run(N + 1, task);
  for (int k = 0; k <= N; ++k) {
    if (node_status[k] != kNodeOk) return false;
  }
  dropped_rows = 0;
  for (int k = 0; k < N; ++k) dropped_rows += cond[k].dropped;
  nominal_parts = NodeMerit{};
  nominal_defect_l1 = (x_nom[0] - x0).lpNorm<1>();
  for (int k = 0; k <= N; ++k) nominal_parts.Add(node_merit[k]);
  for (int k = 0; k < N; ++k) nominal_defect_l1 += defect[k].lpNorm<1>();
  nominal_infeasible = nominal_defect_l1 > 0.0;
  nominal_merit = Merit(nominal_parts, nominal_defect_l1);
  return std::isfinite(nominal_merit);
}

// Equality condensation at one stage (parallel LQ phase). Gauss-Jordan elimination with complete pivoting
// on [D C e]: m pivot inputs P (pivots of D), p = nu - m free inputs z = du_F, and
//   du_P = Yx dx + y - M z,   i.e.  du = T dx + t + Nt z,  T = [Yx; 0], t = [y; 0], Nt = [-M; I].
// Substituting into the stage model gives an unconstrained LQ stage in (dx, z):
//   dx' = Ab dx + Bb z + cb,  Ab = A + B_P Yx,  Bb = B_F - B_P M,  cb = d + B_P y,
//   Qb = Q + T'R T + T'P + P'T,  Rb = Nt'R Nt,  Pb = Nt'(R T + P),  qb = q + T'(R t + r) + P't,  rb = Nt'(R t + r).
// Nt is not orthonormal: the Levenberg-Marquardt term reg Nt'Nt in z equals reg I on the null space of D,
// i.e. the same regularisation as with an orthonormal basis. Rows of D that are (numerically) linear
// combinations of the pivoted rows, e.g. a zero row of a pure state constraint, are not projected: they
// enter the stage cost as the quadratic penalty (rho_eq / 2) |e_i + C_i dx + D_i du|^2 instead.
void SlqSolver::Impl::Condense(int k, int worker) {
  StageApproximation& a = approx[k];
  Condensed& c = cond[k];
  CondenseScratch& w = cscratch[worker];
  const int ne = a.num_equalities;
  c.m = 0;
  c.dropped = 0;
  if (ne == 0) return;
  auto G = w.Gt.leftCols(ne);  // one equality [D_i C_i e_i]^T per column
  G.topRows(nu) = a.D.topRows(ne).transpose();
  G.middleRows(nu, nx) = a.C.topRows(ne).transpose();
  G.row(nu + nx) = a.g.head(ne).transpose();
  const double tol = 1e-8 * std::max(1.0, G.topRows(nu).cwiseAbs().maxCoeff());
  std::fill(w.is_pivot.begin(), w.is_pivot.end(), 0);
  int active = ne;
  for (int i = 0; i < ne; ++i) w.rows[i] = i;
  int m = 0;
  while (active > 0) {
    // Complete pivoting. Pivoted inputs are exactly zero in the unpivoted rows (below), so no mask is needed.
    double best = 0.0;
    int bi = -1, bc = -1;
    for (int ii = 0; ii < active; ++ii) {
      Eigen::Index j = 0;
      const double v = G.col(w.rows[ii]).head(nu).cwiseAbs().maxCoeff(&j);
      if (v > best) {
        best = v;
        bi = ii;
        bc = static_cast<int>(j);
      }
    }
    if (!(best > tol)) break;  // the remaining rows depend on the pivoted ones
    const int i = w.rows[bi];
    w.rows[bi] = w.rows[--active];
    G.col(i) *= 1.0 / G(bc, i);
    G(bc, i) = 1.0;
    for (int r = 0; r < ne; ++r) {
      if (r == i) continue;
      const double f = G(bc, r);
      if (f != 0.0) {
        G.col(r) -= f * G.col(i);
        G(bc, r) = 0.0;
      }
    }
    w.is_pivot[bc] = 1;
    c.perm[m] = bc;
    w.pivot_row[m] = i;
    ++m;
  }
  // Dependent rows: quadratic penalty on the original rows, added to the stage cost.
  const double rho_eq = settings.equality_merit_penalty;
  for (int d = 0; d < active; ++d) {
    const int i = w.rows[d];
    const double e = a.g[i];
    a.Q.noalias() += rho_eq * a.C.row(i).transpose() * a.C.row(i);
    a.R.noalias() += rho_eq * a.D.row(i).transpose() * a.D.row(i);
    a.P.noalias() += rho_eq * a.D.row(i).transpose() * a.C.row(i);
    a.q.noalias() += (rho_eq * e) * a.C.row(i).transpose();
    a.r.noalias() += (rho_eq * e) * a.D.row(i).transpose();
  }
  c.dropped = active;
  c.m = m;
  if (m == 0) return;
  const int p = nu - m;
  // Free inputs: those coupled to the pivots (nonzero column of M) first, then the decoupled ones (M column
  // exactly zero, e.g. inputs that no equality involves): products with M only run over the pc coupled ones.
  int pc = 0;
  for (int j = 0, f = m, d = nu - 1; j < nu; ++j) {
    if (w.is_pivot[j]) continue;
    bool coupled = false;
    for (int t = 0; t < m && !coupled; ++t) coupled = G(j, w.pivot_row[t]) != 0.0;
    if (coupled) {
      c.perm[f++] = j;
      ++pc;
    } else {
      c.perm[d--] = j;
    }
  }
  c.pc = pc;
  auto M = c.M.topLeftCorner(m, p);
  const auto Mc = c.M.topLeftCorner(m, pc);
  auto Yx = c.Yx.topRows(m);
  auto y = c.y.head(m);
  for (int j = 0; j < m; ++j) {
    const auto col = G.col(w.pivot_row[j]);
    for (int f = 0; f < p; ++f) M(j, f) = col[c.perm[m + f]];
    Yx.row(j) = -col.segment(nu, nx).transpose();
    y[j] = -col[nu + nx];
  }
  // Inputs permuted to [P F].
  for (int j = 0; j < nu; ++j) {
    const int pj = c.perm[j];
    w.Bp.col(j) = a.B.col(pj);
    w.Pp.row(j) = a.P.row(pj);
    w.rp[j] = a.r[pj];
    for (int i = 0; i < nu; ++i) w.Rp(i, j) = a.R(c.perm[i], pj);
  }
  const auto BP = w.Bp.leftCols(m);
  const auto RxP = w.Rp.leftCols(m);  // R(:, P)
  c.Ab = a.A;
  c.Ab.noalias() += BP * Yx;
  c.cb = defect[k];
  c.cb.noalias() += BP * y;
  // Z = R T + P, zy = R t + r (permuted rows).
  w.Z = w.Pp;
  w.Z.noalias() += RxP * Yx;
  w.zy = w.rp;
  w.zy.noalias() += RxP * y;
  // Qb = Q + Yx' E + E' Yx with E = (Z_P + P_P) / 2 = R_PP Yx / 2 + P_P.
  auto E = w.E.topRows(m);
  E = 0.5 * (w.Z.topRows(m) + w.Pp.topRows(m));
  w.X.noalias() = Yx.transpose() * E;
  c.Qb = a.Q + w.X + w.X.transpose();
  c.qb = a.q;
  c.qb.noalias() += Yx.transpose() * w.zy.head(m);
  c.qb.noalias() += w.Pp.topRows(m).transpose() * y;
  c.Gx.setZero();
  if (p == 0) return;
  auto Bb = c.Bb.leftCols(p);
  Bb = w.Bp.rightCols(p);
  Bb.leftCols(pc).noalias() -= BP * Mc;
  auto Pb = c.Pb.topRows(p);
  Pb = w.Z.bottomRows(p);
  Pb.topRows(pc).noalias() -= Mc.transpose() * w.Z.topRows(m);
  auto rb = c.rb.head(p);
  rb = w.zy.tail(p);
  rb.head(pc).noalias() -= Mc.transpose() * w.zy.head(m);
  auto W = w.W.leftCols(p);  // R Nt
  W = w.Rp.rightCols(p);
  W.leftCols(pc).noalias() -= RxP * Mc;
  auto Rb = c.Rb.topLeftCorner(p, p);
  Rb = W.bottomRows(p);
  Rb.topRows(pc).noalias() -= Mc.transpose() * W.topRows(m);
  auto NtN = c.NtN.topLeftCorner(p, p);  // [I + Mc'Mc, 0; 0, I]
  NtN.setIdentity();
  NtN.topLeftCorner(pc, pc).noalias() += Mc.transpose() * Mc;
  // The particular solution T dx + t is not orthogonal to the null space: regularising |P_null du|^2 (as an
  // orthonormal basis does) adds reg (Nt'Nt z - M'(Yx dx + y)) to the z gradient and reg T'P_null T to the
  // value function.
  auto MtYx = c.MtYx.topRows(p);  // rows pc.. are zero
  MtYx.setZero();
  MtYx.topRows(pc).noalias() = Mc.transpose() * Yx;
  c.Mty.head(p).setZero();
  c.Mty.head(pc).noalias() = Mc.transpose() * y;
  if (pc == 0) return;
  // Gx (lower triangle only: the backward pass builds S from its lower triangle), in the smaller of the two
  // dimensions: (Mc'Yx)'(I + Mc'Mc)^{-1}(Mc'Yx) = Yx'Yx - Yx'(I + Mc Mc')^{-1} Yx (push-through identity).
  if (pc <= m) {
    auto L = w.L.topLeftCorner(pc, pc);
    L = NtN.topLeftCorner(pc, pc);
    Eigen::Ref<MatrixXd> l_ref(L);
    Eigen::LLT<Eigen::Ref<MatrixXd>> llt(l_ref);  // I + Mc'Mc is SPD
    auto G1 = w.Z.topRows(pc);
    G1 = MtYx.topRows(pc);
    llt.matrixL().solveInPlace(G1);
    c.Gx.selfadjointView<Eigen::Lower>().rankUpdate(G1.transpose());
  } else {
    auto L = w.L.topLeftCorner(m, m);
    L.setIdentity();
    L.selfadjointView<Eigen::Lower>().rankUpdate(Mc);  // I + Mc Mc' (lower)
    Eigen::Ref<MatrixXd> l_ref(L);
    Eigen::LLT<Eigen::Ref<MatrixXd>> llt(l_ref);
    auto G1 = w.Z.topRows(m);
    G1 = Yx;
    llt.matrixL().solveInPlace(G1);
    c.Gx.selfadjointView<Eigen::Lower>().rankUpdate(Yx.transpose());
    c.Gx.selfadjointView<Eigen::Lower>().rankUpdate(G1.transpose(), -1.0);
  }
}

// Backward Riccati pass (discrete-time, with defects d_k = f(x_k, u_k) - x_{k+1}) on the condensed stages
// (in (dx, z), z = du without equalities):
//   Qxx = Qb + Ab'S Ab, Qzz = Rb + Bb'S Bb + reg Nt'Nt, Qzx = Pb + Bb'S Ab, qx = qb + Ab'(s + S cb),
//   qz = rb + Bb'(s + S cb); z = Kz dx + kz = -Qzz^{-1}(Qzx dx + qz);
//   S <- Qxx + Qzx'Kz - reg Kz'Nt'Nt Kz,  s <- qx + Qzx'kz - reg Kz'Nt'Nt kz  (value of the regularised policy).
// The O(reg) terms are dropped while reg is small (always for s at nodes without equalities, as before).
int SlqSolver::Impl::Backward() {
  S = terminal.Q;
  s = terminal.q;
  dV1 = 0;
  dV2 = 0;
  for (int k = N - 1; k >= 0; --k) {
    const StageApproximation& a = approx[k];
    const Condensed& c = cond[k];
    const bool eq = c.m > 0;
    const int m = c.m, p = nu - m;
    const MatrixXd& Ab = eq ? c.Ab : a.A;
    const MatrixXd& Qb = eq ? c.Qb : a.Q;
    const VectorXd& qb = eq ? c.qb : a.q;
    MatrixXd& Kk = K[k];
    VectorXd& kk = kff[k];
    sd0 = s;  // s + S d: the original qu = r + B'(s + S d) for the model decrease
    sd0.noalias() += S * defect[k];
    if (eq) {
      sd = s;
      sd.noalias() += S * c.cb;
    } else {
      sd = sd0;
    }
    SA.noalias() = S * Ab;
    Qxx = Qb;
    Qxx.triangularView<Eigen::Lower>() += Ab.transpose() * SA;  // symmetric: lower triangle only
    qx = qb;
    qx.noalias() += Ab.transpose() * sd;
    auto Kzm = Kz.topRows(p);
    auto kzv = kz.head(p);
    auto Qzxm = Qzx.topRows(p);
    bool large_reg = false;
    if (p > 0) {
      const auto Bb = eq ? c.Bb.leftCols(p) : a.B.leftCols(p);
      auto SBm = SB.leftCols(p);
      SBm.noalias() = S * Bb;
      auto Qzzm = Qzz.topLeftCorner(p, p);
      Qzzm = eq ? c.Rb.topLeftCorner(p, p) : a.R.topLeftCorner(p, p);
      Qzzm.triangularView<Eigen::Lower>() += Bb.transpose() * SBm;  // LLT reads the lower triangle
      Qzxm = eq ? c.Pb.topRows(p) : a.P.topRows(p);
      Qzxm.noalias() += SBm.transpose() * Ab;
      auto qzv = qz.head(p);
      qzv = eq ? c.rb.head(p) : a.r.head(p);
      qzv.noalias() += Bb.transpose() * sd;
      if (!eq) large_reg = reg > 1e-6 * (1.0 + Qzzm.diagonal().cwiseAbs().maxCoeff());
      if (eq) {  // regularised model: Qzz + reg Nt'Nt, Qzx - reg M'Yx, qz - reg M'y (Qzx, qz regularised in place)
        Qzzm.noalias() += reg * c.NtN.topLeftCorner(p, p);
        Qzxm.noalias() -= reg * c.MtYx.topRows(p);
        qzv.noalias() -= reg * c.Mty.head(p);
      } else {
        Qzzm.diagonal().array() += reg;
      }
      Eigen::Ref<MatrixXd> qzz_ref(Qzzm);
      Eigen::LLT<Eigen::Ref<MatrixXd>> llt(qzz_ref);
      if (llt.info() != Eigen::Success) return 1;
      // (as before: with equalities the test uses the diagonal of the Cholesky factor)
      if (eq) large_reg = reg > 1e-6 * (1.0 + Qzzm.diagonal().cwiseAbs().maxCoeff());
      // G = L^{-1} Qzx, Kz = -L^{-T} G, and Qzx'Kz = -G'G (a symmetric rank-p update of S below).
      auto Gm = Wz.topRows(p);
      Gm = Qzxm;
      llt.matrixL().solveInPlace(Gm);
      Kzm = Gm;
      llt.matrixU().solveInPlace(Kzm);
      Kzm = -Kzm;
      kzv = -qzv;
      llt.solveInPlace(kzv);
    }
    // Policy in the original coordinates: du_P = Yx dx + y - M (Kz dx + kz), du_F = Kz dx + kz.
    if (eq) {
      auto KPm = KP.topRows(m);
      auto kPm = kP.head(m);
      KPm = c.Yx.topRows(m);
      kPm = c.y.head(m);
      if (c.pc > 0) {
        KPm.noalias() -= c.M.topLeftCorner(m, c.pc) * Kzm.topRows(c.pc);
        kPm.noalias() -= c.M.topLeftCorner(m, c.pc) * kzv.head(c.pc);
      }
      for (int j = 0; j < m; ++j) {
        Kk.row(c.perm[j]) = KPm.row(j);
        kk[c.perm[j]] = kPm[j];
      }
      for (int f = 0; f < p; ++f) {
        Kk.row(c.perm[m + f]) = Kzm.row(f);
        kk[c.perm[m + f]] = kzv[f];
      }
    } else {
      Kk = Kzm;
      kk = kzv;
    }
    // LQ model decrease in the original coordinates: dV1 += k'qu, dV2 += k'Quu k (Quu without reg).
    Bk.noalias() = a.B * kk;
    tu.noalias() = a.R * kk;
    sd.noalias() = S * Bk;
    const double kq = kk.dot(a.r) + Bk.dot(sd0);
    dV1 += kq;
    dV2 += kk.dot(tu) + Bk.dot(sd);
    // Value function (Qzx, qz regularised here; Qxx, Gx: lower triangles). Without equalities as before:
    // textbook S = Qxx + Qzx'Kz = Qxx - G'G, s = qx + Qzx'kz, exact value of the unregularised model (- reg K'K, - reg K'k) when reg is large.
    // With equalities: s exact, s = qx + Qzx'kz + reg (Yx'M kz + Kz'(M'y - Nt'Nt kz)); S textbook for the
    // regularised model, Qxx + reg T'P_null T + Qzx'Kz, or exact when reg is large:
    // S = Qxx + Qzx'Kz + reg (Yx'M Kz + Kz'(M'Yx - Nt'Nt Kz)).
    s = qx;
    if (!large_reg) {
      S = Qxx;
      if (eq) S.noalias() += reg * c.Gx;
      if (p > 0) S.selfadjointView<Eigen::Lower>().rankUpdate(Wz.topRows(p).transpose(), -1.0);
      for (int j = 1; j < nx; ++j) S.col(j).head(j) = S.row(j).head(j).transpose();
    } else {
      for (int j = 1; j < nx; ++j) Qxx.col(j).head(j) = Qxx.row(j).head(j).transpose();
      S = Qxx;
    }
    if (p > 0) {
      s.noalias() += Qzxm.transpose() * kzv;
      if (eq) {
        auto tzv = tz.head(p);
        tzv = c.Mty.head(p);
        tzv.noalias() -= c.NtN.topLeftCorner(p, p) * kzv;
        s.noalias() += reg * (Kzm.transpose() * tzv);
        s.noalias() += reg * (c.MtYx.topRows(p).transpose() * kzv);
      } else if (large_reg) {
        s.noalias() -= reg * (Kzm.transpose() * kzv);
      }
      if (large_reg) S.noalias() += Qzxm.transpose() * Kzm;
      if (eq && large_reg) {
        auto W2 = Wz.topRows(p);
        W2 = c.MtYx.topRows(p);
        W2.noalias() -= c.NtN.topLeftCorner(p, p) * Kzm;
        S.noalias() += reg * (Kzm.transpose() * W2);
        S.noalias() += reg * (c.MtYx.topRows(p).transpose() * Kzm);
      } else if (large_reg) {
        S.noalias() -= reg * (Kzm.transpose() * Kzm);
      }
    }
    if (large_reg) {
      St = S.transpose();
      S += St;
      S *= 0.5;
    }
    if (!(std::isfinite(dV1) && std::isfinite(dV2) && Finite(Kk))) return 2;
  }
  return Finite(S) && Finite(s) ? 0 : 2;
}

// Closed-loop rollout u = u_nom + alpha k + K (x - x_nom) through the problem's own dynamics.
void SlqSolver::Impl::RunTrial(Trial& t, int worker, bool feedforward) {
  t.ok = false;
  t.merit_parts = NodeMerit{};
  t.x[0] = x0;
  for (int k = 0; k < N; ++k) {
    VectorXd& u = t.u[k];
    if (feedforward) {
      t.dx = t.x[k] - x_nom[k];
      if (t.feedback_scale != 1.0) t.dx *= t.feedback_scale;  // in place: no temporary in the rollout
      u = u_nom[k] + t.alpha * kff[k];
      u.noalias() += K[k] * t.dx;
    } else {
      u = u_nom[k];
    }
    StageValues& v = t.values[k];
    v.x_next.setZero();
    v.cost = 0;
    v.num_equalities = 0;
    v.num_inequalities = 0;
    v.g.setZero();
    v.h.setZero();
    if (!Finite(u) || !problem.EvaluateStage(k, t.x[k], u, worker, v) || !CheckStage(v)) return;
    t.x[k + 1] = v.x_next;
    t.merit_parts.Add(StageMerit(v, k));
  }
  TerminalValues& tv = t.terminal;
  tv.cost = 0;
  tv.num_inequalities = 0;
  tv.h.setZero();
  if (!problem.EvaluateTerminal(t.x[N], worker, tv)) return;
  if (tv.num_inequalities < 0 || tv.num_inequalities > mt) return;
  if (!(std::isfinite(tv.cost) && Finite(tv.h.head(tv.num_inequalities)))) return;
  t.merit_parts.Add(TerminalMerit(tv));
  t.merit = Merit(t.merit_parts, 0.0);
  t.ok = std::isfinite(t.merit);
}

// Backtracking line search, several step sizes at a time (the largest accepted step wins, so the
// result does not depend on the number of threads). A dynamically infeasible nominal (first iteration
// from a guess or after a shift) has no comparable merit: if no step passes Armijo, the best trial is taken,
// unless its merit exceeds kInfeasibleMeritGrowth max(1, |nominal merit|) (diverged rollouts). Every trial
// carries the full feedback K (x - x_nom), so when the new x0 is far from the nominal's (an MPC whose robot did
// not follow the last plan) no step size helps; then the trials are repeated with the feedback scaled by alpha
// too (u = u_nom + alpha (k + K dx): towards the nominal inputs as alpha -> 0) before the search fails.
int SlqSolver::Impl::LineSearch() {
  rollouts = 0;
  const int found = LineSearchWithFeedback(false);
  if (found >= 0 || !nominal_infeasible) return found;
  return LineSearchWithFeedback(true);
}

int SlqSolver::Impl::LineSearchWithFeedback(bool scaled_feedback) {
  const int T = static_cast<int>(trials.size());
  const int count = static_cast<int>(alphas.size());
  int best = -1;
  double best_merit = std::numeric_limits<double>::infinity();
  int best_slot_alpha_index = -1;
  // The full step alone first (usually accepted in MPC), then `threads` step sizes at a time.
  for (int start = 0; start < count;) {
    const int batch = start == 0 ? 1 : std::min(T, count - start);
    for (int i = 0; i < batch; ++i) {
      trials[i].alpha = alphas[start + i];
      trials[i].feedback_scale = scaled_feedback ? alphas[start + i] : 1.0;
    }
    auto task = [this](int i, int worker) { RunTrial(trials[i], worker, true); };
    pool.Run(batch, task);
    rollouts += batch;
    for (int i = 0; i < batch; ++i) {
      const Trial& t = trials[i];
      if (!t.ok) continue;
      if (Acceptable(t) || (settings.real_time_iteration && settings.rti_full_step)) return i;
      if (nominal_infeasible && t.merit < best_merit) {
        best_merit = t.merit;
        best_slot_alpha_index = start + i;
      }
    }
    start += batch;
  }
  if (best_slot_alpha_index >= 0 &&
      !(best_merit <= kInfeasibleMeritGrowth * std::max(1.0, std::abs(nominal_merit)))) {
    best_slot_alpha_index = -1;  // every rollout diverged: keep the nominal, the line search failed
  }
  if (best_slot_alpha_index >= 0) {  // re-run the best step (its slot was overwritten by later batches)
    trials[0].alpha = alphas[best_slot_alpha_index];
    trials[0].feedback_scale = scaled_feedback ? trials[0].alpha : 1.0;
    RunTrial(trials[0], 0, true);
    ++rollouts;
    if (trials[0].ok) best = 0;
  }
  return best;
}

template <class Stages>
void SlqSolver::Impl::UpdateMultipliers(const Stages& stages, const TerminalValues& term) {
  if (settings.inequality_method != InequalityMethod::kAugmentedLagrangian) return;
  for (int k = 0; k < N; ++k) {
    const StageValues& v = stages[k];
    for (int i = 0; i < v.num_inequalities; ++i) lambda[k][i] = AugmentedLagrangianUpdate(v.h[i], lambda[k][i], rho);
    for (int i = v.num_inequalities; i < mi; ++i) lambda[k][i] = 0.0;
  }
  for (int i = 0; i < term.num_inequalities; ++i)
    lambda_terminal[i] = AugmentedLagrangianUpdate(term.h[i], lambda_terminal[i], rho);
}

void SlqSolver::Impl::Accept(Trial& t) {
  std::swap(x_nom, t.x);
  std::swap(u_nom, t.u);
  nominal_parts = t.merit_parts;
  nominal_merit = t.merit;
  nominal_defect_l1 = 0;
  nominal_infeasible = false;
}

const SolveResult& SlqSolver::Impl::Solve(double t0, const VectorXd& x0_in) {
  const auto start = Clock::now();
  result.iteration_timings.clear();
  result.iterations = 0;
  if (x0_in.size() != nx || !x0_in.allFinite()) {
    result.status = SolveStatus::kInvalidInput;
    return result;
  }
  x0 = x0_in;
  problem.PrepareSolve(t0);
  for (int k = 0; k <= N; ++k) x_nom[k] = solution.x[k];
  for (int k = 0; k < N; ++k) u_nom[k] = solution.u[k];
  for (int k = 0; k < N; ++k) lambda_backup[k] = lambda[k];
  lambda_terminal_backup = lambda_terminal;
  rho = settings.al_penalty;
  reg = settings.regularization;

  auto finish = [&](SolveStatus status) -> const SolveResult& {
    result.status = status;
    if (status == SolveStatus::kNumericalFailure || status == SolveStatus::kInvalidInput) {
      for (int k = 0; k < N; ++k) lambda[k] = lambda_backup[k];  // previous solution kept intact
      lambda_terminal = lambda_terminal_backup;
    } else {
      for (int k = 0; k <= N; ++k) solution.x[k] = x_nom[k];
      for (int k = 0; k < N; ++k) {
        solution.u[k] = u_nom[k];
        solution.K[k] = K[k];
      }
      rollout_pending = false;
      result.cost = nominal_parts.cost;
      result.merit = nominal_merit;
      result.max_equality_violation = nominal_parts.eq_max;
      result.max_inequality_violation = nominal_parts.ineq_max;
      result.dependent_equalities = dropped_rows;
    }
    if (settings.print) {
      std::printf("slq: %s after %d iterations, cost %.9g merit %.9g |g| %.3g viol %.3g (%.3f ms)\n",
                  ToString(status), result.iterations, result.cost, result.merit, result.max_equality_violation,
                  result.max_inequality_violation, Ms(start, Clock::now()));
    }
    return result;
  };

  if (rollout_pending) {  // no guess: roll out the stored inputs (zero at first) from x0
    RunTrial(trials[0], 0, false);
    if (!trials[0].ok) return finish(SolveStatus::kNumericalFailure);
    Accept(trials[0]);
  }

  const bool rti = settings.real_time_iteration;
  const int iterations = rti ? settings.rti_iterations : settings.max_iterations;
  const bool al = settings.inequality_method == InequalityMethod::kAugmentedLagrangian;
  bool need_lq = true;
  bool last_failed = false;
  double previous_ineq = std::numeric_limits<double>::infinity();
  for (int it = 0; it < iterations; ++it) {
    Timing timing;
    const auto t_begin = Clock::now();
    result.iterations = it + 1;
    if (need_lq) {
      if (!RunLq()) {
        for (int k = 0; k <= N; ++k) {
          if (node_status[k] == kNodeInvalid) return finish(SolveStatus::kInvalidInput);
        }
        return finish(SolveStatus::kNumericalFailure);
      }
      need_lq = false;
    }
    const auto t_lq = Clock::now();
    int backward = 0;
    for (;;) {
      backward = Backward();
      if (backward != 1) break;
      reg = std::max(10.0 * reg, 1e-9);  // Levenberg-Marquardt retry on an indefinite projected Quu
      if (reg > settings.max_regularization) break;
    }
    if (backward != 0) return finish(SolveStatus::kNumericalFailure);
    const auto t_backward = Clock::now();
    const double merit_before = nominal_merit;
    const bool was_infeasible = nominal_infeasible;
    const double expected = ExpectedDecrease(1.0);
    const int accepted = LineSearch();
    const auto t_forward = Clock::now();
    timing.lq_ms = Ms(t_begin, t_lq);
    timing.backward_ms = Ms(t_lq, t_backward);
    timing.forward_ms = Ms(t_backward, t_forward);
    timing.total_ms = Ms(t_begin, t_forward);
    timing.step = accepted >= 0 ? trials[accepted].alpha : 0.0;
    timing.rollouts = rollouts;
    timing.regularization = reg;
    result.iteration_timings.push_back(timing);

    const double scale = std::max(1.0, std::abs(merit_before));
    if (accepted >= 0) {
      Trial& t = trials[accepted];
      Accept(t);
      last_failed = false;
      need_lq = true;
      reg = std::max(0.1 * reg, settings.regularization);
      const bool constraints_ok = nominal_parts.eq_max <= settings.constraint_tolerance &&
                                  (!al || nominal_parts.ineq_max <= settings.constraint_tolerance);
      if (settings.print) {
        std::printf("slq: it %2d alpha %.4g merit %.9g -> %.9g |g| %.3g viol %.3g reg %.1e\n", it, t.alpha,
                    merit_before, nominal_merit, nominal_parts.eq_max, nominal_parts.ineq_max, reg);
      }
      const double relative_change = std::abs(merit_before - nominal_merit) / scale;
      if (!rti && !was_infeasible && constraints_ok && relative_change <= settings.cost_tolerance) {
        return finish(SolveStatus::kConverged);
      }
      // Augmented Lagrangian outer update (PHR): after every iteration in RTI mode (Sleiman et al. 2021),
      // else once the inner SLQ iterations have settled; the penalty grows when the violation does not
      // shrink by 4x between updates. The merit of the nominal is recomputed by the next RunLq().
      if (al && (rti || relative_change <= std::max(settings.cost_tolerance, kAlInnerTolerance))) {
        UpdateMultipliers(t.values, t.terminal);
        if (!rti && nominal_parts.ineq_max > 0.25 * previous_ineq) {
          rho = std::min(rho * settings.al_penalty_growth, std::min(kMaxAlPenalty, kAlPenaltyRange * settings.al_penalty));
        }
        previous_ineq = nominal_parts.ineq_max;
      }
    } else {
      last_failed = true;
      const bool constraints_ok = nominal_parts.eq_max <= settings.constraint_tolerance &&
                                  (!al || nominal_parts.ineq_max <= settings.constraint_tolerance);
      if (settings.print) {
        std::printf("slq: it %2d line search failed (expected decrease %.3g) reg %.1e\n", it, expected, reg);
      }
      const bool stalled = !was_infeasible && expected <= settings.cost_tolerance * scale;
      if (!rti && stalled && constraints_ok) return finish(SolveStatus::kConverged);
      if (al && stalled) {  // inner loop done but inequalities violated: outer AL update at the nominal
        UpdateMultipliers(approx, terminal);
        if (!rti && nominal_parts.ineq_max > 0.25 * previous_ineq) {
          rho = std::min(rho * settings.al_penalty_growth, std::min(kMaxAlPenalty, kAlPenaltyRange * settings.al_penalty));
        }
        previous_ineq = nominal_parts.ineq_max;
        need_lq = true;
        last_failed = false;
        continue;
      }
      if (rti && stalled) {  // already at a (local) optimum of the merit: nothing to do in this iteration
        last_failed = false;
        continue;
      }
      reg = std::max(10.0 * reg, 1e-6);
      if (reg > settings.max_regularization) return finish(SolveStatus::kLineSearchFailed);
    }
  }
  if (last_failed) return finish(SolveStatus::kLineSearchFailed);
  return finish(rti ? SolveStatus::kRealTimeIterationDone : SolveStatus::kMaxIterations);
}

// ---------------------------------------------------------------------------------------------------------

SlqSolver::SlqSolver(Problem& problem, SolverSettings settings) {
  ValidateSettings(settings);
  const ProblemDimensions d = problem.Dimensions();
  if (d.nx <= 0 || d.nu <= 0 || d.nodes <= 0) {
    std::ostringstream os;
    os << "Problem::Dimensions(): nx, nu and nodes must be > 0 (got nx " << d.nx << ", nu " << d.nu << ", nodes "
       << d.nodes << ")";
    Fail(os.str());
  }
  if (d.max_equalities < 0 || d.max_equalities > d.nu || d.max_inequalities < 0 || d.max_terminal_inequalities < 0) {
    std::ostringstream os;
    os << "Problem::Dimensions(): need 0 <= max_equalities <= nu and max_inequalities, "
          "max_terminal_inequalities >= 0 (got max_equalities "
       << d.max_equalities << ", nu " << d.nu << ", max_inequalities " << d.max_inequalities
       << ", max_terminal_inequalities " << d.max_terminal_inequalities << ")";
    Fail(os.str());
  }
  impl_ = std::make_unique<Impl>(problem, settings);
  impl_->Allocate();
}

SlqSolver::~SlqSolver() = default;

void SlqSolver::SetInitialGuess(const std::vector<VectorXd>& x, const std::vector<VectorXd>& u) {
  Impl& m = *impl_;
  if (static_cast<int>(u.size()) != m.N) {
    Fail("SetInitialGuess: u must have N = " + std::to_string(m.N) + " entries, got " + std::to_string(u.size()));
  }
  if (!x.empty() && static_cast<int>(x.size()) != m.N + 1) {
    Fail("SetInitialGuess: x must be empty or have N + 1 = " + std::to_string(m.N + 1) + " entries, got " +
         std::to_string(x.size()));
  }
  for (int k = 0; k < m.N; ++k) {
    if (u[k].size() != m.nu || !u[k].allFinite()) {
      Fail("SetInitialGuess: u[" + std::to_string(k) + "] must be finite with size nu = " + std::to_string(m.nu));
    }
  }
  for (size_t k = 0; k < x.size(); ++k) {
    if (x[k].size() != m.nx || !x[k].allFinite()) {
      Fail("SetInitialGuess: x[" + std::to_string(k) + "] must be finite with size nx = " + std::to_string(m.nx));
    }
  }
  for (int k = 0; k < m.N; ++k) {
    m.solution.u[k] = u[k];
    m.solution.K[k].setZero();
  }
  for (size_t k = 0; k < x.size(); ++k) m.solution.x[k] = x[k];
  m.rollout_pending = x.empty();
}

void SlqSolver::ShiftSolution(int shift_nodes) {
  Impl& m = *impl_;
  if (shift_nodes <= 0) return;
  const int N = m.N;
  const int s = std::min(shift_nodes, N);
  Trajectory& t = m.solution;
  for (int k = 0; k <= N; ++k) t.x[k] = t.x[std::min(k + s, N)];
  for (int k = 0; k < N; ++k) {
    const int src = std::min(k + s, N - 1);
    t.u[k] = t.u[src];
    t.K[k] = t.K[src];
    m.lambda[k] = m.lambda[src];
  }
}

void SlqSolver::SetSolutionInput(int k, const VectorXd& u) {
  Impl& m = *impl_;
  if (k < 0 || k >= m.N) Fail("SetSolutionInput: stage " + std::to_string(k) + " outside [0, N)");
  if (u.size() != m.solution.u[k].size()) Fail("SetSolutionInput: input size " + std::to_string(u.size()) +
                                                 ", expected " + std::to_string(m.solution.u[k].size()));
  m.solution.u[k] = u;
  m.solution.K[k].setZero();  // the gain belonged to the replaced input (e.g. another contact mode)
}

const SolveResult& SlqSolver::Solve(double t0, const VectorXd& x0) { return impl_->Solve(t0, x0); }
const Trajectory& SlqSolver::Solution() const { return impl_->solution; }
const SolveResult& SlqSolver::Result() const { return impl_->result; }
const SolverSettings& SlqSolver::Settings() const { return impl_->settings; }
const ProblemDimensions& SlqSolver::Dimensions() const { return impl_->dims; }

void SlqSolver::SetSettings(const SolverSettings& settings) {
  ValidateSettings(settings);
  Impl& m = *impl_;
  if (settings.threads != m.settings.threads) {
    Fail("SetSettings: threads cannot change after construction (was " + std::to_string(m.settings.threads) +
         ", got " + std::to_string(settings.threads) + ")");
  }
  m.settings = settings;
  m.alphas.clear();
  for (double alpha = 1.0; alpha >= settings.min_step * (1.0 - 1e-12); alpha *= 0.5) m.alphas.push_back(alpha);
  m.result.iteration_timings.reserve(std::max(settings.max_iterations, settings.rti_iterations) + 1);
}

}  // namespace alma::ocp
