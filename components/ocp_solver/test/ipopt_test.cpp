// Constrained nonlinear toy problem (unicycle with input bounds, one state-input equality per stage and an
// active terminal inequality) solved by the SLQ solver and by Ipopt (an independent interior-point NLP
// solver, exact first and second derivatives written out below) on the same discretisation.
#include "alma/ocp_solver/slq_solver.hpp"
#include "unicycle.hpp"

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <utility>
#include <vector>

namespace alma::ocp {
namespace {

using test::UnicycleParams;
using test::UnicycleProblem;
using Ipopt::Index;
using Ipopt::Number;

// Variables z = (u_0, x_1, u_1, x_2, ..., u_{N-1}, x_N); x_0 fixed. Constraints per stage:
// x_{k+1} - f(x_k, u_k) = 0 (3 rows), s_k - v_k sin(theta_k) = 0; then py_N <= py_max.
class UnicycleNlp : public Ipopt::TNLP {
 public:
  UnicycleNlp(UnicycleParams p, VectorXd x0) : p_(p), x0_(std::move(x0)) {
    N_ = p_.nodes;
    n_ = 6 * N_;
    m_ = 4 * N_ + 1;
    std::vector<double> z(n_, 0.1);
    Jacobian(z.data(), &jac_rows_, &jac_cols_, nullptr);
    Hessian(z.data(), 1.0, std::vector<double>(m_, 1.0).data(), nullptr);
  }
  std::vector<double> solution;
  double objective = 0;
  Ipopt::SolverReturn status = Ipopt::INTERNAL_ERROR;

  static int U(int k) { return 6 * k; }          // u_k
  static int X(int j) { return 6 * (j - 1) + 3; } // x_j, j >= 1

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& style) override {
    n = n_;
    m = m_;
    nnz_jac_g = static_cast<Index>(jac_rows_.size());
    nnz_h_lag = static_cast<Index>(hess_index_.size());
    style = TNLP::C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    for (int i = 0; i < n; ++i) {
      xl[i] = -1e19;
      xu[i] = 1e19;
    }
    for (int k = 0; k < N_; ++k) {
      xl[U(k)] = -p_.v_max;
      xu[U(k)] = p_.v_max;
      xl[U(k) + 1] = -p_.w_max;
      xu[U(k) + 1] = p_.w_max;
    }
    for (int i = 0; i < m; ++i) gl[i] = gu[i] = 0.0;
    gl[m - 1] = -1e19;
    gu[m - 1] = p_.py_max;
    return true;
  }
  bool get_starting_point(Index n, bool, Number* z, bool, Number*, Number*, Index, bool, Number*) override {
    for (int i = 0; i < n; ++i) z[i] = 0.0;
    for (int j = 1; j <= N_; ++j)
      for (int i = 0; i < 3; ++i) z[X(j) + i] = x0_[i];
    return true;
  }
  bool eval_f(Index, const Number* z, bool, Number& f) override {
    f = 0;
    for (int k = 0; k < N_; ++k) {
      const double v = z[U(k)], w = z[U(k) + 1], s = z[U(k) + 2];
      f += 0.5 * p_.dt * (p_.wv * v * v + p_.ww * w * w + p_.ws * s * s);
    }
    for (int i = 0; i < 3; ++i) f += 0.5 * p_.wf * std::pow(z[X(N_) + i] - p_.goal[i], 2);
    return true;
  }
  bool eval_grad_f(Index n, const Number* z, bool, Number* g) override {
    for (int i = 0; i < n; ++i) g[i] = 0;
    for (int k = 0; k < N_; ++k) {
      g[U(k)] = p_.dt * p_.wv * z[U(k)];
      g[U(k) + 1] = p_.dt * p_.ww * z[U(k) + 1];
      g[U(k) + 2] = p_.dt * p_.ws * z[U(k) + 2];
    }
    for (int i = 0; i < 3; ++i) g[X(N_) + i] = p_.wf * (z[X(N_) + i] - p_.goal[i]);
    return true;
  }
  bool eval_g(Index, const Number* z, bool, Index, Number* g) override {
    for (int k = 0; k < N_; ++k) {
      double xk[3];
      State(z, k, xk);
      const double v = z[U(k)], w = z[U(k) + 1], s = z[U(k) + 2], dt = p_.dt;
      const double* xn = z + X(k + 1);
      g[4 * k + 0] = xn[0] - (xk[0] + dt * v * std::cos(xk[2]));
      g[4 * k + 1] = xn[1] - (xk[1] + dt * s);
      g[4 * k + 2] = xn[2] - (xk[2] + dt * w);
      g[4 * k + 3] = s - v * std::sin(xk[2]);
    }
    g[4 * N_] = z[X(N_) + 1];
    return true;
  }
  bool eval_jac_g(Index, const Number* z, bool, Index, Index nele, Index* rows, Index* cols, Number* values) override {
    if (values == nullptr) {
      for (Index i = 0; i < nele; ++i) {
        rows[i] = jac_rows_[i];
        cols[i] = jac_cols_[i];
      }
      return true;
    }
    std::vector<double> vals;
    Jacobian(z, nullptr, nullptr, &vals);
    for (Index i = 0; i < nele; ++i) values[i] = vals[i];
    return true;
  }
  bool eval_h(Index, const Number* z, bool, Number obj_factor, Index, const Number* lambda, bool, Index nele,
              Index* rows, Index* cols, Number* values) override {
    if (values == nullptr) {
      for (const auto& [rc, i] : hess_index_) {
        rows[i] = rc.first;
        cols[i] = rc.second;
      }
      return true;
    }
    std::vector<double> vals(nele, 0.0);
    Hessian(z, obj_factor, lambda, &vals);
    for (Index i = 0; i < nele; ++i) values[i] = vals[i];
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn st, Index n, const Number* z, const Number*, const Number*, Index,
                         const Number*, const Number*, Number obj, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    status = st;
    objective = obj;
    solution.assign(z, z + n);
  }

  VectorXd u(int k) const { return Eigen::Map<const VectorXd>(solution.data() + U(k), 3); }
  VectorXd x(int j) const { return j == 0 ? x0_ : VectorXd(Eigen::Map<const VectorXd>(solution.data() + X(j), 3)); }

 private:
  void State(const Number* z, int k, double* xk) const {
    for (int i = 0; i < 3; ++i) xk[i] = k == 0 ? x0_[i] : z[X(k) + i];
  }
  // Constraint Jacobian in a fixed order (structure and values from the same code).
  void Jacobian(const Number* z, std::vector<Index>* rows, std::vector<Index>* cols, std::vector<double>* vals) const {
    auto add = [&](int r, int c, double v) {
      if (rows) rows->push_back(r);
      if (cols) cols->push_back(c);
      if (vals) vals->push_back(v);
    };
    for (int k = 0; k < N_; ++k) {
      double xk[3];
      State(z, k, xk);
      const double v = z[U(k)], th = xk[2], dt = p_.dt;
      const int r = 4 * k;
      for (int i = 0; i < 3; ++i) add(r + i, X(k + 1) + i, 1.0);
      if (k > 0) {
        for (int i = 0; i < 3; ++i) add(r + i, X(k) + i, -1.0);
        add(r + 0, X(k) + 2, dt * v * std::sin(th));
        add(r + 3, X(k) + 2, -v * std::cos(th));
      }
      add(r + 0, U(k), -dt * std::cos(th));
      add(r + 1, U(k) + 2, -dt);
      add(r + 2, U(k) + 1, -dt);
      add(r + 3, U(k) + 2, 1.0);
      add(r + 3, U(k), -std::sin(th));
    }
    add(4 * N_, X(N_) + 1, 1.0);
  }
  // Lower triangle of the Lagrangian Hessian (exact): objective + sum lambda_i * d2 c_i.
  void Hessian(const Number* z, double sigma, const Number* lambda, std::vector<double>* vals) {
    auto add = [&](int a, int b, double v) {
      const std::pair<int, int> rc(std::max(a, b), std::min(a, b));
      if (vals == nullptr) {
        if (!hess_index_.count(rc)) {
          const int next = static_cast<int>(hess_index_.size());
          hess_index_[rc] = next;
        }
        return;
      }
      (*vals)[hess_index_.at(rc)] += v;
    };
    for (int k = 0; k < N_; ++k) {
      add(U(k), U(k), sigma * p_.dt * p_.wv);
      add(U(k) + 1, U(k) + 1, sigma * p_.dt * p_.ww);
      add(U(k) + 2, U(k) + 2, sigma * p_.dt * p_.ws);
      if (k > 0) {
        const double v = z[U(k)], th = z[X(k) + 2], dt = p_.dt;
        const double l0 = lambda[4 * k], l3 = lambda[4 * k + 3];
        // c0 = px+ - px - dt v cos(th): d2/dth2 = dt v cos(th), d2/dv dth = dt sin(th)
        // c3 = s - v sin(th):          d2/dth2 = v sin(th),    d2/dv dth = -cos(th)
        add(X(k) + 2, X(k) + 2, l0 * dt * v * std::cos(th) + l3 * v * std::sin(th));
        add(X(k) + 2, U(k), l0 * dt * std::sin(th) - l3 * std::cos(th));
      }
    }
    for (int i = 0; i < 3; ++i) add(X(N_) + i, X(N_) + i, sigma * p_.wf);
  }

  UnicycleParams p_;
  VectorXd x0_;
  int N_ = 0, n_ = 0, m_ = 0;
  std::vector<Index> jac_rows_, jac_cols_;
  std::map<std::pair<int, int>, int> hess_index_;
};

struct Reference {
  double cost = 0;
  std::vector<VectorXd> x, u;
};

Reference SolveWithIpopt(const UnicycleParams& p, const VectorXd& x0) {
  Ipopt::SmartPtr<UnicycleNlp> nlp = new UnicycleNlp(p, x0);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetNumericValue("tol", 1e-10);
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetIntegerValue("max_iter", 500);
  EXPECT_EQ(app->Initialize(), Ipopt::Solve_Succeeded);
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
  EXPECT_EQ(status, Ipopt::Solve_Succeeded);
  Reference r;
  r.cost = nlp->objective;
  for (int j = 0; j <= p.nodes; ++j) r.x.push_back(nlp->x(j));
  for (int k = 0; k < p.nodes; ++k) r.u.push_back(nlp->u(k));
  return r;
}

double MaxInputDiff(const Trajectory& t, const Reference& r) {
  double m = 0;
  for (size_t k = 0; k < r.u.size(); ++k) m = std::max(m, (t.u[k] - r.u[k]).cwiseAbs().maxCoeff());
  return m;
}

// Inequality count: 4 input bounds per stage + 1 terminal.
int InequalityCount(const UnicycleParams& p) { return 4 * p.nodes + 1; }

TEST(IpoptReference, ActiveConstraintsAtTheReference) {
  // The reference is informative only if the bounds and the terminal inequality are active.
  UnicycleParams p;
  const Reference ref = SolveWithIpopt(p, VectorXd::Zero(3));
  double v_max = 0, w_max = 0;
  for (const auto& u : ref.u) {
    v_max = std::max(v_max, std::abs(u[0]));
    w_max = std::max(w_max, std::abs(u[1]));
  }
  EXPECT_GT(v_max, p.v_max - 1e-6);
  EXPECT_GT(w_max, p.w_max - 1e-6);
  EXPECT_NEAR(ref.x.back()[1], p.py_max, 1e-6);
}

TEST(IpoptReference, RelaxedBarrierMatchesIpopt) {
  UnicycleParams p;
  const VectorXd x0 = VectorXd::Zero(3);
  const Reference ref = SolveWithIpopt(p, x0);
  UnicycleProblem problem(p);
  SolverSettings s;
  s.max_iterations = 200;
  s.cost_tolerance = 1e-10;
  s.constraint_tolerance = 1e-8;
  SlqSolver solver(problem, s);
  // Barrier continuation mu = 1e-1 ... 1e-6, warm started; delta = mu / 100 keeps the relaxed (quadratic)
  // branch inactive for multipliers up to 2 mu / delta = 200.
  double mu = 1e-1;
  for (; mu >= 0.99e-6; mu *= 0.1) {
    s.barrier_mu = mu;
    s.barrier_delta = mu / 100.0;
    solver.SetSettings(s);
    const SolveResult& r = solver.Solve(0.0, x0);
    ASSERT_EQ(r.status, SolveStatus::kConverged) << "mu " << mu << ": " << ToString(r.status);
  }
  mu *= 10.0;
  const SolveResult& r = solver.Result();
  // On the central path every active inequality carries lambda_i h_i = mu, so to first order the cost
  // exceeds the true optimum by at most (number of inequalities) * mu; factor 2 for higher-order terms.
  const double tolerance = 2.0 * InequalityCount(p) * mu;
  EXPECT_NEAR(r.cost, ref.cost, tolerance) << "ipopt " << ref.cost << " slq " << r.cost;
  std::printf("barrier: ipopt cost %.10f slq cost %.10f (tolerance %.2e), max |du| %.2e\n", ref.cost, r.cost,
              tolerance, MaxInputDiff(solver.Solution(), ref));
  EXPECT_GE(r.cost, ref.cost - 1e-7);  // Ipopt's optimum is a lower bound for a feasible point
  EXPECT_LT(r.max_equality_violation, 1e-8);
  EXPECT_LT(r.max_inequality_violation, 1e-12);  // the barrier stays strictly feasible here
  EXPECT_LT(MaxInputDiff(solver.Solution(), ref), 1e-2);
}

TEST(IpoptReference, AugmentedLagrangianMatchesIpopt) {
  UnicycleParams p;
  const VectorXd x0 = VectorXd::Zero(3);
  const Reference ref = SolveWithIpopt(p, x0);
  UnicycleProblem problem(p);
  SolverSettings s;
  s.inequality_method = InequalityMethod::kAugmentedLagrangian;
  // The multiplier error contracts by about H / (H + rho) per outer update, H the reduced Hessian of the
  // inputs (O(30) here through the terminal cost): rho = 1000 converges in O(100) iterations.
  s.al_penalty = 1000.0;
  s.al_penalty_growth = 1.0;
  s.max_iterations = 400;
  s.cost_tolerance = 1e-12;
  s.constraint_tolerance = 1e-7;
  SlqSolver solver(problem, s);
  const SolveResult& r = solver.Solve(0.0, x0);
  ASSERT_EQ(r.status, SolveStatus::kConverged) << ToString(r.status) << " after " << r.iterations;
  // The AL converges to the exact KKT point: the remaining cost error is of the order of the allowed
  // inequality violation times the multipliers.
  EXPECT_NEAR(r.cost, ref.cost, 1e-6 * (1.0 + std::abs(ref.cost))) << "ipopt " << ref.cost << " slq " << r.cost;
  std::printf("augmented Lagrangian: ipopt cost %.10f slq cost %.10f, %d iterations, max |du| %.2e\n", ref.cost,
              r.cost, r.iterations, MaxInputDiff(solver.Solution(), ref));
  EXPECT_LT(r.max_equality_violation, 1e-7);
  EXPECT_LT(r.max_inequality_violation, 1e-7);
  EXPECT_LT(MaxInputDiff(solver.Solution(), ref), 1e-5);
}

}  // namespace
}  // namespace alma::ocp
