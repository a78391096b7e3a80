// `alma bench qp [--json]`: solve times of the Goldfarb-Idnani QP solver and of the hierarchical QP on
// WBC-sized problems (42 variables: 24 accelerations + 6 contact forces x 3, see MakeWbcLikeQp), for comparison
// with GUIDE section 6 (qpOASES 0.33 ms mean for 42 variables; Goldfarb-Idnani 30 variables 0.05-0.17 ms).
#include "alma/cli/registry.hpp"
#include "realtime.hpp"
#include "alma/wbc/hierarchical_qp.hpp"
#include "alma/wbc/qp_problems.hpp"
#include "alma/wbc/qp_solver.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace alma::wbc {
namespace {

struct Samples {
  std::vector<double> us;
  std::vector<int> iterations;
  int optimal = 0;
  int total = 0;
};

nlohmann::json Stats(std::vector<double> v) {
  if (v.empty()) return {{"median", nullptr}, {"p99", nullptr}, {"max", nullptr}, {"mean", nullptr}};
  std::sort(v.begin(), v.end());
  double sum = 0.0;
  for (double x : v) sum += x;
  const auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5))]; };
  return {{"median", at(0.5)}, {"p99", at(0.99)}, {"max", v.back()}, {"mean", sum / v.size()}};
}

nlohmann::json Case(const std::string& name, int n, int m_eq, int m_in, bool warm, const Samples& s) {
  std::vector<double> it(s.iterations.begin(), s.iterations.end());
  nlohmann::json its = Stats(it);
  return {{"name", name},        {"variables", n},         {"equalities", m_eq},
          {"inequalities", m_in}, {"warm_start", warm},    {"solves", s.total},
          {"optimal", s.optimal}, {"iterations", {{"median", its["median"]}, {"max", its["max"]}}},
          {"solve_us", Stats(s.us)}};
}

template <class F>
double TimeUs(F&& f) {
  // Pause between solves (like a control loop): keeps SCHED_FIFO below the kernel's RT throttling budget.
  std::this_thread::sleep_for(std::chrono::microseconds(300));
  const auto t0 = std::chrono::steady_clock::now();
  f();
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::micro>(t1 - t0).count();
}

// Cold solves of independent problems and warm solves of a slowly varying sequence (like control cycles).
void BenchQp(const std::vector<DenseQp>& problems, int cycles, std::uint64_t seed, Samples& cold, Samples& warm) {
  const DenseQp& p0 = problems.front();
  const int n = static_cast<int>(p0.g.size()), meq = static_cast<int>(p0.b.size());
  const int min = static_cast<int>(p0.lb.size());
  QpSolver cold_solver(n, meq, min);
  QpSettings ws;
  ws.warm_start = true;
  QpSolver warm_solver(n, meq, min, ws);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 0.01);
  for (const DenseQp& qp : problems) {
    for (int rep = 0; rep < 3; ++rep) {
      const double us = TimeUs([&] { cold_solver.Solve(qp.H, qp.g, qp.A, qp.b, qp.C, qp.lb, qp.ub); });
      cold.us.push_back(us);
      cold.iterations.push_back(cold_solver.result().iterations);
      cold.optimal += cold_solver.result().status == QpStatus::Optimal;
      ++cold.total;
    }
    Eigen::VectorXd g = qp.g;
    Eigen::VectorXd b = qp.b;
    warm_solver.Solve(qp.H, g, qp.A, b, qp.C, qp.lb, qp.ub);
    for (int c = 0; c < cycles; ++c) {
      for (int k = 0; k < n; ++k) g(k) *= 1.0 + normal(rng);
      for (int k = 0; k < meq; ++k) b(k) += normal(rng) * (1.0 + std::abs(b(k)));
      const double us = TimeUs([&] { warm_solver.Solve(qp.H, g, qp.A, b, qp.C, qp.lb, qp.ub); });
      warm.us.push_back(us);
      warm.iterations.push_back(warm_solver.result().iterations);
      warm.optimal += warm_solver.result().status == QpStatus::Optimal;
      ++warm.total;
    }
  }
}

// The WBC-like QP as a 3-level stack: (0) equalities + hard torque/friction rows, (1) acceleration tracking,
// (2) force tracking and regularisation.
void BenchHqp(const std::vector<DenseQp>& problems, int nv, HqpMode mode, Samples& out, int& variables) {
  const DenseQp& p0 = problems.front();
  const int n = static_cast<int>(p0.g.size()), meq = static_cast<int>(p0.b.size());
  const int min = static_cast<int>(p0.lb.size()), nf = n - nv;
  HierarchicalQp hqp(n, {{"dynamics", 0, meq, 0},
                         {"limits", 0, 0, 2 * min, 1.0, true},
                         {"motion", 1, nv, 0},
                         {"forces", 2, nf, 0, 1.0},
                         {"regularization", 2, n, 0, 1e-4}});
  for (const DenseQp& qp : problems) {
    HqpTask& dyn = hqp.task(0);
    dyn.SetSizes(meq, 0);
    dyn.A() = qp.A;
    dyn.b() = qp.b;
    HqpTask& lim = hqp.task(1);
    int rows = 0;
    for (int i = 0; i < min; ++i) rows += std::isfinite(qp.lb(i)) + std::isfinite(qp.ub(i));
    lim.SetSizes(0, rows);
    rows = 0;
    for (int i = 0; i < min; ++i) {
      if (std::isfinite(qp.ub(i))) {
        lim.C().row(rows) = qp.C.row(i);
        lim.d()(rows++) = qp.ub(i);
      }
      if (std::isfinite(qp.lb(i))) {
        lim.C().row(rows) = -qp.C.row(i);
        lim.d()(rows++) = -qp.lb(i);
      }
    }
    HqpTask& motion = hqp.task(2);  // H = diag(1) + T'T on accelerations: track H^-1 (-g)
    motion.SetSizes(nv, 0);
    motion.A().setZero();
    motion.A().leftCols(nv).setIdentity();
    motion.b() = -qp.g.head(nv);
    HqpTask& forces = hqp.task(3);
    forces.SetSizes(nf, 0);
    forces.A().setZero();
    forces.A().rightCols(nf).setIdentity();
    forces.b() = -qp.g.tail(nf) / 0.1;
    HqpTask& reg = hqp.task(4);
    reg.SetSizes(n, 0);
    reg.A().setIdentity();
    reg.b().setZero();
    for (int rep = 0; rep < 3; ++rep) {
      const double us = TimeUs([&] { hqp.Solve(mode); });
      out.us.push_back(us);
      out.iterations.push_back(hqp.result().iterations);
      out.optimal += hqp.result().status == QpStatus::Optimal;
      ++out.total;
      variables = std::max(variables, hqp.result().variables);
    }
  }
}

void AddBenchQp(CLI::App& parent) {
  auto* cmd = parent.add_subcommand("qp", "QP solver and hierarchical-QP solve times on WBC-sized problems");
  static bool json = false;
  static int count = 200;
  static std::uint64_t seed = 1;
  cmd->add_flag("--json", json, "print JSON");
  cmd->add_option("--problems", count, "problems per case")->check(CLI::Range(1, 100000));
  cmd->add_option("--seed", seed, "random seed");
  static bool realtime = true;
  cmd->add_option("--realtime", realtime, "measure under SCHED_FIFO 50 if permitted (true|false)");
  cmd->callback([] {
    nlohmann::json cases = nlohmann::json::array();
    const int cycles = 10;
    const std::string scheduler = realtime ? cli::TryRealtime() : std::string("other");
    {
      std::vector<DenseQp> problems;
      for (int i = 0; i < count; ++i) problems.push_back(MakeWbcLikeQp(seed * 100003 + i, 24, 6));
      const DenseQp& p = problems.front();
      const int n = static_cast<int>(p.g.size()), meq = static_cast<int>(p.b.size()),
                min = static_cast<int>(p.lb.size());
      Samples cold, warm;
      BenchQp(problems, cycles, seed, cold, warm);
      cases.push_back(Case("wbc_like_42", n, meq, min, false, cold));
      cases.push_back(Case("wbc_like_42", n, meq, min, true, warm));
      Samples h, w;
      int hv = 0, wv = 0;
      BenchHqp(problems, 24, HqpMode::Hierarchical, h, hv);
      BenchHqp(problems, 24, HqpMode::Weighted, w, wv);
      cases.push_back(Case("hqp_3_levels_wbc_like_42", hv, meq, 2 * min, true, h));
      cases.push_back(Case("weighted_wbc_like_42", wv, meq, 2 * min, true, w));
    }
    const std::vector<RandomQpOptions> random_cases = {{42, 18, 56}, {30, 10, 40}, {60, 30, 100}};
    for (const RandomQpOptions& o : random_cases) {
      std::vector<DenseQp> problems;
      for (int i = 0; i < count; ++i) problems.push_back(MakeRandomQp(seed * 7919 + i, o));
      Samples cold, warm;
      BenchQp(problems, cycles, seed + 1, cold, warm);
      const std::string name = "random_" + std::to_string(o.n);
      cases.push_back(Case(name, o.n, o.m_eq, o.m_in, false, cold));
      cases.push_back(Case(name, o.n, o.m_eq, o.m_in, true, warm));
    }
    if (realtime) cli::LeaveRealtime();
    nlohmann::json out = {{"benchmark", "qp"},
                          {"scheduler", scheduler},
                          {"solver", "goldfarb-idnani dense active set (alma_qp)"},
                          {"cases", cases},
                          {"reference", {{"qpoases_42_vars_mean_us", 330}, {"qpoases_42_vars_worst_us", 4500},
                                         {"goldfarb_idnani_30_vars_us", {50, 170}}, {"target_median_us", 200},
                                         {"target_max_us", 1000}}}};
    if (json) {
      std::cout << out.dump(2) << "\n";
      return;
    }
    std::printf("%-26s %5s %4s %4s %5s %9s %9s %9s %6s\n", "case", "n", "meq", "min", "warm", "median_us", "p99_us",
                "max_us", "iters");
    for (const auto& c : cases) {
      std::printf("%-26s %5d %4d %4d %5s %9.1f %9.1f %9.1f %6.0f\n", c["name"].get<std::string>().c_str(),
                  c["variables"].get<int>(), c["equalities"].get<int>(), c["inequalities"].get<int>(),
                  c["warm_start"].get<bool>() ? "yes" : "no", c["solve_us"]["median"].get<double>(),
                  c["solve_us"]["p99"].get<double>(), c["solve_us"]["max"].get<double>(),
                  c["iterations"]["median"].get<double>());
    }
  });
}

ALMA_CLI_COMMAND("bench", AddBenchQp);

}  // namespace
}  // namespace alma::wbc
