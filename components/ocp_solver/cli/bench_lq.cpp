// `alma bench lq`: one SLQ iteration (LQ approximation + projected Riccati backward pass + line search)
// on random linear-quadratic problems of the planner's size (nx 32 / nu 35 and nx 34 / nu 50, N 100),
// with and without state-input equalities. Prints JSON with --json. Run in Release builds.
#include "alma/cli/registry.hpp"
#include "alma/ocp_solver/lq_problem.hpp"
#include "alma/ocp_solver/slq_solver.hpp"

#include <Eigen/Cholesky>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

namespace {

// Textbook unconstrained Riccati recursion on the same data (dynamic-size Eigen, preallocated): the
// baseline of GUIDE section 6 ("2.0 ms for nx 32, nu 35, N 100"), timed here under the same machine load.
double TextbookRiccatiMs(const alma::ocp::LqProblem& p) {
  using Eigen::MatrixXd;
  const auto d = p.Dimensions();
  const int nx = d.nx, nu = d.nu;
  MatrixXd S = p.Qf(), SA(nx, nx), SB(nx, nu), Qxx(nx, nx), Quu(nu, nu), Qux(nu, nx), K(nu, nx);
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = d.nodes - 1; k >= 0; --k) {
    const auto& st = p.Stages()[k];
    SA.noalias() = S * st.A;
    SB.noalias() = S * st.B;
    Qxx = st.Q;
    Qxx.noalias() += st.A.transpose() * SA;
    Quu = st.R;
    Quu.noalias() += st.B.transpose() * SB;
    Qux = st.P;
    Qux.noalias() += SB.transpose() * st.A;
    Eigen::LLT<Eigen::Ref<MatrixXd>> llt(Quu);
    K = -Qux;
    llt.solveInPlace(K);
    S = Qxx;
    S.noalias() += Qux.transpose() * K;
  }
  const auto t1 = std::chrono::steady_clock::now();
  if (!S.allFinite()) return -1.0;
  return std::chrono::duration<double, std::milli>(t1 - t0).count();
}

struct Stats {
  double median = 0, min = 0, max = 0;
};

Stats Summarize(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.median = v[v.size() / 2];
  s.min = v.front();
  s.max = v.back();
  return s;
}

nlohmann::json ToJson(const Stats& s) { return {{"median", s.median}, {"min", s.min}, {"max", s.max}}; }

void AddBenchLq(CLI::App& parent) {
  auto* cmd = parent.add_subcommand("lq", "SLQ iteration timing on random LQ problems (nx 32/nu 35, nx 34/nu 50)");
  auto json = std::make_shared<bool>(false);
  auto repeats = std::make_shared<int>(50);
  auto threads = std::make_shared<int>(1);
  auto nodes = std::make_shared<int>(100);
  cmd->add_flag("--json", *json, "Print JSON");
  cmd->add_option("--repeats", *repeats, "Timed solves per case")->check(CLI::Range(1, 100000));
  cmd->add_option("--threads", *threads, "Solver worker threads")->check(CLI::Range(1, 64));
  cmd->add_option("--nodes", *nodes, "Horizon N")->check(CLI::Range(1, 100000));
  cmd->callback([=] {
    using namespace alma::ocp;
    struct Case {
      int nx, nu, m;
    };
    const std::vector<Case> cases = {{32, 35, 0}, {32, 35, 6}, {32, 35, 12}, {34, 50, 0}, {34, 50, 6}, {34, 50, 12}};
    nlohmann::json out;
    out["benchmark"] = "ocp_solver_lq";
    out["nodes"] = *nodes;
    out["threads"] = *threads;
    out["repeats"] = *repeats;
    out["what"] =
        "one real-time iteration per Solve(): lq_ms = LQ approximation (parallel), backward_ms = projected "
        "Riccati pass, forward_ms = closed-loop rollout + line search, iteration_ms = sum, solve_ms = whole Solve()";
    for (const Case& c : cases) {
      LqProblem problem = LqProblem::Random(c.nx, c.nu, *nodes, c.m, 42, std::max(8, *threads));
      SolverSettings settings;
      settings.real_time_iteration = true;
      settings.rti_iterations = 1;
      settings.threads = *threads;
      SlqSolver solver(problem, settings);
      const Eigen::VectorXd x0 = Eigen::VectorXd::Constant(c.nx, 0.1);
      for (int i = 0; i < 3; ++i) solver.Solve(0.0, x0);  // warm up (first solve rolls out and converges)
      std::vector<double> lq, backward, forward, iteration, solve, textbook;
      std::string status;
      for (int i = 0; i < *repeats; ++i) {
        // A new initial state every solve (as in MPC): the nominal starts off x0 and the step is non-trivial.
        const Eigen::VectorXd xi = x0 * (1.0 + 0.05 * std::sin(1.0 + i));
        const auto t0 = std::chrono::steady_clock::now();
        const SolveResult& r = solver.Solve(0.0, xi);
        const auto t1 = std::chrono::steady_clock::now();
        status = ToString(r.status);
        if (r.iteration_timings.empty()) continue;
        const Timing& t = r.iteration_timings.front();
        lq.push_back(t.lq_ms);
        backward.push_back(t.backward_ms);
        forward.push_back(t.forward_ms);
        iteration.push_back(t.total_ms);
        solve.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
        textbook.push_back(TextbookRiccatiMs(problem));
      }
      nlohmann::json j;
      j["nx"] = c.nx;
      j["nu"] = c.nu;
      j["equalities_per_stage"] = c.m;
      j["status"] = status;
      j["lq_ms"] = ToJson(Summarize(lq));
      j["backward_ms"] = ToJson(Summarize(backward));
      j["forward_ms"] = ToJson(Summarize(forward));
      j["iteration_ms"] = ToJson(Summarize(iteration));
      j["solve_ms"] = ToJson(Summarize(solve));
      j["textbook_riccati_ms"] = ToJson(Summarize(textbook));
      out["cases"].push_back(j);
      if (!*json) {
        std::cout << "nx " << c.nx << " nu " << c.nu << " eq " << c.m << ": backward " << Summarize(backward).median
                  << " ms, iteration " << Summarize(iteration).median << " ms (lq " << Summarize(lq).median
                  << ", forward " << Summarize(forward).median << "), textbook Riccati " << Summarize(textbook).median
                  << " ms, status " << status << "\n";
      }
    }
    if (*json) std::cout << out.dump(2) << "\n";
  });
}

ALMA_CLI_COMMAND("bench", AddBenchLq);

}  // namespace
