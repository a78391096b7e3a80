// `alma plan <scenario>`: MPC closed loop in the planner's own model; `alma bench mpc --json`.
#include "alma/cli/registry.hpp"
#include "alma/model/model.hpp"
#include "alma/planner/plan_runner.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <thread>

namespace alma::planner {
namespace {

void PrintTable(const PlanRunResult& r) {
  std::printf("scenario %s (planner model): %s\n", r.scenario.c_str(), r.success ? "SUCCESS" : "FAILED");
  std::printf("  %-28s %12s %12s  %s\n", "criterion", "value", "threshold", "pass");
  for (const auto& c : r.criteria)
    std::printf("  %-28s %12.4g %12.4g  %s\n", c.name.c_str(), c.value, (c.at_least ? 1 : 1) * c.threshold,
                c.pass ? "yes" : "NO");
  for (const auto& o : r.objects) {
    std::printf("  object %-10s final", o.id.c_str());
    for (int i = 0; i < o.final_position.size(); ++i) std::printf(" %.4f", o.final_position[i]);
    std::printf("  target");
    for (int i = 0; i < o.target.size(); ++i) std::printf(" %.4f", o.target[i]);
    std::printf("\n");
  }
  std::vector<double> s = r.solve_ms;
  std::sort(s.begin(), s.end());
  if (!s.empty())
    std::printf("  MPC: %d updates, %d failed, solve median %.2f ms, max %.2f ms\n", r.mpc_updates, r.mpc_failures,
                s[s.size() / 2], s.back());
}

void AddPlan(CLI::App& app) {
  auto* cmd = app.add_subcommand("plan", "Run a scenario's MPC in closed loop against the planner's own model (no Bullet)");
  auto scenario = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto sets = std::make_shared<std::vector<std::string>>();
  auto verbose = std::make_shared<bool>(false);
  cmd->add_option("scenario", *scenario, "Built-in scenario name (alma scenario list) or a scenario YAML file")->required();
  cmd->add_option("--out", *out, "Output directory for trajectories.csv, contacts.csv, metrics.json and PNG plots");
  cmd->add_option("--set", *sets, "Override a scenario value: key=value (e.g. objects.door.stiffness=5)")->take_all();
  cmd->add_flag("--verbose,-v", *verbose, "Print every MPC update");
  cmd->callback([=] {
    Scenario s;
    try {
      s = LoadScenario(*scenario, *sets);
    } catch (const std::exception& e) {
      std::cerr << "alma plan: " << e.what() << "\n";
      throw cli::ExitCode(2);
    }
    PlanRunResult r;
    try {
      r = RunPlan(s, *verbose);
    } catch (const std::exception& e) {
      std::cerr << "alma plan: " << e.what() << "\n";
      throw cli::ExitCode(1);
    }
    PrintTable(r);
    if (!out->empty()) {
      WritePlanOutputs(r, *out);
      std::printf("  outputs in %s\n", out->c_str());
    }
    if (!r.success) throw cli::ExitCode(1);
  });
}

struct Stat {
  double median = 0, p95 = 0;
};
Stat Stats(std::vector<double> v) {
  if (v.empty()) return {};
  std::sort(v.begin(), v.end());
  return {v[v.size() / 2], v[std::min(v.size() - 1, static_cast<size_t>(0.95 * v.size()))]};
}

/// Times MPC iterations (RTI mode, one iteration per update) along the scenario's own closed loop.
nlohmann::json BenchCase(const std::string& name, const std::string& scenario_name, int threads, int updates,
                         const std::vector<std::string>& sets) {
  Scenario s = LoadScenario(scenario_name, sets);
  auto model = std::make_shared<const model::Model>(model::Model::FromUrdfFile(s.planner.urdf_path, model::ModelOptions::AlmaC()));
  const PlannerConfig c = ResolveRobotDefaults(*model, s.planner);
  auto problem = std::make_shared<ContactImplicitProblem>(model, c, threads);
  MpcSettings ms;
  ms.iterations_per_update = 1;
  ms.initial_iterations = s.run.initial_iterations;
  ms.threads = threads;
  Mpc mpc(problem, ms);
  Eigen::VectorXd x = problem->InitialState();
  mpc.Update(0.0, x);
  std::vector<double> total, lq, backward, forward;
  const double period = 1.0 / s.run.mpc_rate;
  for (int i = 1; i <= updates; ++i) {
    mpc.plan().State(i * period, x);  // follow the plan: the state the robot would be in
    mpc.Update(i * period, x);
    for (const auto& t : mpc.LastResult().iteration_timings) {
      total.push_back(t.total_ms);
      lq.push_back(t.lq_ms);
      backward.push_back(t.backward_ms);
      forward.push_back(t.forward_ms);
    }
  }
  auto js = [](const Stat& st) { return nlohmann::json{{"median", st.median}, {"p95", st.p95}}; };
  const auto d = problem->Dimensions();
  return {{"name", name}, {"scenario", scenario_name}, {"nx", d.nx}, {"nu", d.nu}, {"nodes", d.nodes},
          {"n_cio", problem->layout().NumPairs()}, {"threads", threads}, {"dt", c.dt}, {"horizon", c.horizon},
          {"iteration_ms", js(Stats(total))}, {"lq_ms", js(Stats(lq))}, {"backward_ms", js(Stats(backward))},
          {"forward_ms", js(Stats(forward))}};
}

void AddBenchMpc(CLI::App& bench) {
  auto* cmd = bench.add_subcommand("mpc", "Time MPC iterations for the door cases (a), (b), (c) of the planner issue");
  auto json = std::make_shared<bool>(false);
  auto updates = std::make_shared<int>(40);
  auto sets = std::make_shared<std::vector<std::string>>();
  cmd->add_option("--set", *sets, "Override a value in every case's scenario (key=value)")->take_all();
  cmd->add_flag("--json", *json, "Print one JSON object");
  cmd->add_option("--updates", *updates, "MPC updates to time per case")->check(CLI::Range(1, 10000));
  cmd->callback([=] {
    const int hw = std::max(1u, std::thread::hardware_concurrency());
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"single_door", "door_push_arm"},
        {"one_door_three_contacts", "door_push_three_contacts"},
        {"two_doors", "two_doors_arm_foot"}};
    nlohmann::json out;
    out["cases"] = nlohmann::json::array();
    for (const auto& [name, scenario] : cases)
      for (int threads : {1, hw}) {
        out["cases"].push_back(BenchCase(name, scenario, threads, *updates, *sets));
        if (hw == 1) break;
      }
    std::cout << (*json ? out.dump() : out.dump(2)) << "\n";
  });
}

ALMA_CLI_COMMAND("", AddPlan);
ALMA_CLI_COMMAND("bench", AddBenchMpc);

}  // namespace
}  // namespace alma::planner
