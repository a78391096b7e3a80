#include "alma/planner/mpc.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace alma::planner {

void Plan::Input(double t, const Eigen::VectorXd& x_measured, Eigen::VectorXd& u_out) const {
  const int k = std::clamp(static_cast<int>(std::floor((t - t0) / dt + 1e-9)), 0, Nodes() - 1);
  u_out = u[k];
  if (!K.empty() && K[k].size() > 0) u_out.noalias() += K[k] * (x_measured - x[k]);
}

void Plan::State(double t, Eigen::VectorXd& x_out) const {
  const double s = std::clamp((t - t0) / dt, 0.0, static_cast<double>(Nodes()));
  const int k = std::min(static_cast<int>(s), Nodes() - 1);
  const double a = s - k;
  x_out = (1.0 - a) * x[k] + a * x[k + 1];
}

Mpc::Mpc(std::shared_ptr<ContactImplicitProblem> problem, MpcSettings settings)
    : problem_(std::move(problem)), settings_(settings) {
  ocp::SolverSettings s = settings_.solver;
  s.threads = std::max(1, settings_.threads);
  solver_ = std::make_unique<ocp::SlqSolver>(*problem_, s);
}

Mpc::~Mpc() = default;

const ocp::SolveResult& Mpc::LastResult() const { return solver_->Result(); }

bool Mpc::Update(double t, const Eigen::VectorXd& x) {
  const int N = problem_->Dimensions().nodes;
  const double dt = problem_->config().dt;
  ocp::SolverSettings s = solver_->Settings();
  if (!started_) {
    // Cold start: hold the current state, static inputs (weight on the stance feet, everything else zero).
    std::vector<Eigen::VectorXd> xs(N + 1, x), us(N);
    for (int k = 0; k < N; ++k) us[k] = problem_->StaticInput(t + k * dt);
    solver_->SetInitialGuess(xs, us);
    s.real_time_iteration = false;
    s.max_iterations = settings_.initial_iterations;
  } else {
    const int shift = static_cast<int>(std::lround((t - last_t0_) / dt));
    if (shift > 0) solver_->ShiftSolution(std::min(shift, N));
    s.real_time_iteration = true;
    s.rti_iterations = settings_.iterations_per_update;
  }
  solver_->SetSettings(s);
  const auto start = std::chrono::steady_clock::now();
  const ocp::SolveResult& result = solver_->Solve(t, x);
  stats_.solve_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  stats_.updates++;
  stats_.last_status = result.status;
  const bool failed = result.status == ocp::SolveStatus::kNumericalFailure ||
                      result.status == ocp::SolveStatus::kInvalidInput;
  const ocp::Trajectory& sol = solver_->Solution();
  bool finite = true;
  for (const auto& v : sol.u) finite = finite && v.allFinite();
  for (const auto& v : sol.x) finite = finite && v.allFinite();
  if (failed || !finite) {
    stats_.failures++;
    return false;  // keep publishing the last good plan
  }
  started_ = true;
  last_t0_ = t;
  plan_.t0 = t;
  plan_.dt = dt;
  plan_.x = sol.x;
  plan_.u = sol.u;
  plan_.K = sol.K;
  plan_.modes.resize(N + 1);
  for (int k = 0; k <= N; ++k) plan_.modes[k] = problem_->ModesAt(t + k * dt);
  plan_.valid = true;
  return true;
}

}  // namespace alma::planner
