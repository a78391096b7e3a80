#pragma once
// Test problem: unicycle with an auxiliary lateral-velocity input, input bounds and one state-input
// equality per stage, explicit Euler with step dt. Shared by the SLQ tests and the Ipopt reference.
//   x = (px, py, theta), u = (v, omega, s)
//   px+ = px + dt v cos(theta),  py+ = py + dt s,  theta+ = theta + dt omega
//   g = s - v sin(theta) = 0                         (state-input equality, D = [-sin(theta), 0, 1])
//   h = (v_max - v, v + v_max, w_max - omega, omega + w_max) >= 0
//   l = dt/2 (wv v^2 + ww omega^2 + ws s^2),  Phi_f = wf/2 |x_N - goal|^2,  h_f = py_max - py_N >= 0
#include "alma/ocp_solver/problem.hpp"

#include <cmath>

namespace alma::ocp::test {

struct UnicycleParams {
  int nodes = 30;
  double dt = 0.1;
  double v_max = 0.7, w_max = 0.6;
  double wv = 0.1, ww = 0.1, ws = 0.1, wf = 100.0;
  double goal[3] = {2.0, 1.0, 0.0};
  double py_max = 0.8;  ///< terminal inequality py_N <= py_max (active: the goal has py = 1)
};

class UnicycleProblem : public Problem {
 public:
  explicit UnicycleProblem(UnicycleParams p = {}) : p_(p) {}
  const UnicycleParams& Params() const { return p_; }

  ProblemDimensions Dimensions() const override {
    ProblemDimensions d;
    d.nx = 3;
    d.nu = 3;
    d.nodes = p_.nodes;
    d.max_equalities = 1;
    d.max_inequalities = 4;
    d.max_terminal_inequalities = 1;
    return d;
  }

  bool EvaluateStage(int k, const VectorXd& x, const VectorXd& u, int worker, StageValues& out) override {
    const double th = x[2], v = u[0], w = u[1], s = u[2], dt = p_.dt;
    out.x_next[0] = x[0] + dt * v * std::cos(th);
    out.x_next[1] = x[1] + dt * s;
    out.x_next[2] = th + dt * w;
    out.cost = 0.5 * dt * (p_.wv * v * v + p_.ww * w * w + p_.ws * s * s);
    out.num_equalities = 1;
    out.g[0] = s - v * std::sin(th);
    out.num_inequalities = 4;
    out.h[0] = p_.v_max - v;
    out.h[1] = v + p_.v_max;
    out.h[2] = p_.w_max - w;
    out.h[3] = w + p_.w_max;
    return true;
  }

  bool LinearizeStage(int k, const VectorXd& x, const VectorXd& u, int worker, StageApproximation& out) override {
    EvaluateStage(k, x, u, worker, out);
    const double th = x[2], v = u[0], dt = p_.dt;
    out.A.setIdentity();
    out.A(0, 2) = -dt * v * std::sin(th);
    out.B(0, 0) = dt * std::cos(th);
    out.B(1, 2) = dt;
    out.B(2, 1) = dt;
    out.r[0] = dt * p_.wv * u[0];
    out.r[1] = dt * p_.ww * u[1];
    out.r[2] = dt * p_.ws * u[2];
    out.R(0, 0) = dt * p_.wv;
    out.R(1, 1) = dt * p_.ww;
    out.R(2, 2) = dt * p_.ws;
    out.C(0, 2) = -v * std::cos(th);
    out.D(0, 0) = -std::sin(th);
    out.D(0, 2) = 1.0;
    out.Hu(0, 0) = -1.0;
    out.Hu(1, 0) = 1.0;
    out.Hu(2, 1) = -1.0;
    out.Hu(3, 1) = 1.0;
    return true;
  }

  bool EvaluateTerminal(const VectorXd& x, int worker, TerminalValues& out) override {
    out.cost = 0.0;
    for (int i = 0; i < 3; ++i) out.cost += 0.5 * p_.wf * (x[i] - p_.goal[i]) * (x[i] - p_.goal[i]);
    out.num_inequalities = 1;
    out.h[0] = p_.py_max - x[1];
    return true;
  }

  bool LinearizeTerminal(const VectorXd& x, int worker, TerminalApproximation& out) override {
    EvaluateTerminal(x, worker, out);
    for (int i = 0; i < 3; ++i) {
      out.q[i] = p_.wf * (x[i] - p_.goal[i]);
      out.Q(i, i) = p_.wf;
    }
    out.Hx(0, 1) = -1.0;
    return true;
  }

 private:
  UnicycleParams p_;
};

}  // namespace alma::ocp::test
