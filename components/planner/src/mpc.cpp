#include "alma/planner/mpc.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace alma::planner {

void Plan::Input(double t, const Eigen::VectorXd& x_measured, Eigen::VectorXd& u_out) const {
  const int k = std::clamp(static_cast<int>(std::floor((t - t0) / dt + 1e-9)), 0, Nodes() - 1);
  u_out = u[k];
  if (K.empty() || K[k].size() == 0) return;
  // Feedback about the planned state at t (linear between the nodes), not about x_k: within a node the state
  // moves under the held input, and gains times that motion would change, e.g., the impulse of a throw.
  const double a = std::clamp((t - t0) / dt - k, 0.0, 1.0);
  u_out.noalias() += K[k] * x_measured;
  u_out.noalias() -= (1.0 - a) * (K[k] * x[k]);
  u_out.noalias() -= a * (K[k] * x[k + 1]);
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
  const ocp::ProblemDimensions d = problem_->Dimensions();
  guess_x_.assign(d.nodes + 1, Eigen::VectorXd::Zero(d.nx));  // the failure path's warm start allocates nothing
  guess_u_.assign(d.nodes, Eigen::VectorXd::Zero(d.nu));
}

Mpc::~Mpc() = default;

const ocp::SolveResult& Mpc::LastResult() const { return solver_->Result(); }

bool Mpc::Update(double t, const Eigen::VectorXd& x) {
  const int N = problem_->Dimensions().nodes;
  const double dt = problem_->config().dt;
  ocp::SolverSettings s = solver_->Settings();
  double t_solve = t;
  const bool restart = started_ && settings_.restart_after_failed_line_searches > 0 &&
                       failed_line_searches_ >= settings_.restart_after_failed_line_searches;
  if (!started_ || restart) {
    // Cold start: hold the current state, static inputs (weight on the stance feet, everything else zero).
    std::vector<Eigen::VectorXd> xs(N + 1, x), us(N);
    for (int k = 0; k < N; ++k) us[k] = problem_->StaticInput(t + k * dt);
    solver_->SetInitialGuess(xs, us);
    s.real_time_iteration = false;
    s.max_iterations = restart ? settings_.restart_iterations : settings_.initial_iterations;
    if (restart) {
      stats_.restarts++;
      failed_line_searches_ = 0;
      solver_t0_ = t;
    }
  } else {
    // The solver's stored solution starts at solver_t0_ (shifted on every update, also after a failure). Its node
    // grid stays fixed while the update times jitter (a clock of 1 ms ticks against dt = 1/60 s): the plan starts
    // at the grid time nearest to t, so that a gait phase boundary never moves across a node between updates (a
    // node whose stance flips under a warm start made for the other stance became a flight node, and the plan
    // diverged within a second of trotting).
    const double source_t0 = solver_t0_;
    const int shift = std::max(0, static_cast<int>(std::lround((t - solver_t0_) / dt)));
    if (shift > 0) {
      solver_->ShiftSolution(std::min(shift, N));
      solver_t0_ += shift * dt;
    }
    if (std::abs(t - solver_t0_) <= kGridTolerance * dt) t_solve = solver_t0_;
    else solver_t0_ = t_solve;  // the update rate does not fit the grid: re-anchor it
    RepairShiftedStages(source_t0, shift);
    // The first node's state is the measured x: open pairs get no force there (exact (2.11), see
    // constraints.open_contact_gap), already in the warm start, so that a shortened line-search step keeps it.
    // (The cold start keeps the relaxed rows: its static inputs have no manipulation force.)
    problem_->ObserveMeasuredState(x);
    for (int k = 0; k < N; ++k) {
      tail_input_ = solver_->Solution().u[k];
      if (problem_->ZeroKnownOpenContacts(k, tail_input_)) solver_->SetSolutionInput(k, tail_input_);
    }
    s.real_time_iteration = true;
    s.rti_iterations = settings_.iterations_per_update;
  }
  solver_->SetSettings(s);
  const auto start = std::chrono::steady_clock::now();
  const ocp::SolveResult& result = solver_->Solve(t_solve, x);
  stats_.solve_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  stats_.updates++;
  stats_.last_status = result.status;
  failed_line_searches_ = result.status == ocp::SolveStatus::kLineSearchFailed ? failed_line_searches_ + 1 : 0;
  bool failed = result.status == ocp::SolveStatus::kNumericalFailure ||
                result.status == ocp::SolveStatus::kInvalidInput || !std::isfinite(result.cost);
  // A real-time iteration from an infeasible (shifted) nominal takes its best trial even when every rollout
  // diverged; a cost that jumps by orders of magnitude over the last good plan's is usually such a step.
  // A jump of the cost over the last good plan's is rejected, but at most kMaxJumpRejections times in a row: the
  // cost can also rise for real (a task time entering the horizon, the shifted tail of the last plan).
  const double reference = std::max(std::abs(last_good_cost_), kCostFloor);
  if (started_ && !restart && !failed && std::abs(result.cost) > kCostJump * reference &&
      jump_rejections_ < kMaxJumpRejections) {
    failed = true;
    ++jump_rejections_;
  } else if (!failed) {
    jump_rejections_ = 0;
  }
  const ocp::Trajectory& sol = solver_->Solution();
  bool finite = true;
  for (const auto& v : sol.u) finite = finite && v.allFinite();
  for (const auto& v : sol.x) finite = finite && v.allFinite();
  if (failed || !finite) {
    stats_.failures++;
    if (plan_.valid) RestoreWarmStart(t);  // the next update starts from the last good plan, not the bad step
    return false;  // keep publishing the last good plan
  }
  started_ = true;
  solver_t0_ = t_solve;
  last_good_cost_ = result.cost;
  plan_.t0 = t_solve;
  plan_.dt = dt;
  plan_.x = sol.x;
  plan_.u = sol.u;
  plan_.K = sol.K;
  plan_.modes.resize(N + 1);
  for (int k = 0; k <= N; ++k) plan_.modes[k] = problem_->ModesAt(t_solve + k * dt);
  plan_.valid = true;
  return true;
}

void Mpc::RestoreWarmStart(double t) {
  const int N = plan_.Nodes();
  const int shift = std::clamp(static_cast<int>(std::lround((t - plan_.t0) / plan_.dt)), 0, N);
  guess_x_.resize(N + 1);
  guess_u_.resize(N);
  for (int k = 0; k <= N; ++k) guess_x_[k] = plan_.x[std::min(k + shift, N)];
  for (int k = 0; k < N; ++k) guess_u_[k] = plan_.u[std::min(k + shift, N - 1)];
  solver_->SetInitialGuess(guess_x_, guess_u_);
  solver_t0_ = plan_.t0 + shift * plan_.dt;
  RepairShiftedStages(plan_.t0, shift);
}

void Mpc::RepairShiftedStages(double source_t0, int shift) {
  // Stage k of the shifted warm start holds the input that was planned for stage min(k + shift, N - 1) of the
  // solution starting at source_t0 (the tail repeats the last input). Where the gait's stance differs between the
  // two times, its ground forces would sit on swing feet and none on the new stance feet, and one real-time
  // iteration does not recover from that: start those stages from the static forces (weight on the stance feet).
  const int N = problem_->Dimensions().nodes;
  const double dt = problem_->config().dt;
  const Layout& l = problem_->layout();
  for (int k = 0; k < N; ++k) {
    const double tk = solver_t0_ + k * dt, ts = source_t0 + std::min(k + shift, N - 1) * dt;
    if (problem_->Stance(tk) == problem_->Stance(ts)) continue;
    tail_input_ = solver_->Solution().u[k];
    const Eigen::VectorXd static_input = problem_->StaticInput(tk);
    for (int i = 0; i < kNumFeet; ++i) tail_input_.segment<3>(l.GaitForce(i)) = static_input.segment<3>(l.GaitForce(i));
    solver_->SetSolutionInput(k, tail_input_);
  }
}

bool PlanReleasesObject(const Plan& plan, const Layout& layout, int object, double force_threshold) {
  if (!plan.valid || plan.u.empty() || object < 0 || object >= layout.NumObjects()) return false;
  for (const Eigen::VectorXd& u : plan.u)
    for (int i = 0; i < layout.NumManipulationPoints(); ++i)
      if (u.segment<3>(layout.ManipulationForce(layout.Pair(i, object))).norm() > force_threshold) return false;
  return true;
}

}  // namespace alma::planner
