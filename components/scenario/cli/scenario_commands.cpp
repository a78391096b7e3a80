// `alma scenario run|list|check` (docs/scenarios.md).
#include "alma/cli/registry.hpp"
#include "alma/planner/scenario.hpp"
#include "alma/scenario/scenario_runner.hpp"

#include <cstdio>
#include <iostream>

namespace alma::scenario {
namespace {

void PrintTable(const nlohmann::json& m) {
  std::printf("scenario %s (full stack, Bullet): %s\n", m["scenario"].get<std::string>().c_str(),
              m["success"].get<bool>() ? "SUCCESS" : "FAILED");
  std::printf("  %-30s %12s %12s  %s\n", "criterion", "value", "threshold", "pass");
  for (const auto& c : m["criteria"]) {
    const std::string value = c["value"].is_number() ? std::to_string(c["value"].get<double>()) : "n/a";
    const bool measured = !c.contains("measured") || c["measured"].get<bool>();
    std::printf("  %-30s %12.12s %12.4g  %s\n", c["name"].get<std::string>().c_str(), value.c_str(),
                c["threshold"].get<double>(), !measured ? "not measured" : (c["pass"].get<bool>() ? "yes" : "NO"));
  }
  for (const auto& o : m["objects"]) {
    std::printf("  object %-10s final", o["id"].get<std::string>().c_str());
    for (const auto& v : o["final"]) std::printf(" %s", v.is_number() ? std::to_string(v.get<double>()).c_str() : "n/a");
    std::printf("  target");
    for (const auto& v : o["target"]) std::printf(" %s", v.is_number() ? std::to_string(v.get<double>()).c_str() : "n/a");
    if (o["estimate_error_max_rel"].is_number())
      std::printf("  estimate error max %.1f %%", 100.0 * o["estimate_error_max_rel"].get<double>());
    std::printf("\n");
  }
  std::printf("  simulated %.2f s in %.1f s wall clock\n", m["sim_time_s"].get<double>(), m["wall_time_s"].get<double>());
}

void AddScenario(CLI::App& app) {
  auto* group = app.add_subcommand("scenario", "The thesis' experiments on the full stack in Bullet (docs/scenarios.md)");
  group->require_subcommand(1);

  auto* list = group->add_subcommand("list", "List the built-in scenarios, one name per line");
  list->callback([] {
    for (const auto& n : planner::BuiltinScenarios()) std::printf("%s\n", n.c_str());
  });

  auto* run = group->add_subcommand("run", "Run a scenario on sim + joint driver + estimator + planner + WBC (lockstep)");
  auto name = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto sets = std::make_shared<std::vector<std::string>>();
  auto quiet = std::make_shared<bool>(false);
  auto no_plots = std::make_shared<bool>(false);
  auto timeout = std::make_shared<double>(3600.0);
  run->add_option("scenario", *name, "Built-in scenario name (alma scenario list) or a scenario YAML file")->required();
  run->add_option("--out", *out, "Output directory (default out/scenarios/<name>)");
  run->add_option("--set", *sets, "Override a scenario value: key=value (e.g. objects.door.stiffness=5)")->take_all();
  run->add_flag("--quiet,-q", *quiet, "No progress lines");
  run->add_flag("--no-plots", *no_plots, "Do not write PNG plots");
  run->add_option("--timeout", *timeout, "Wall-clock limit in seconds (failure when reached)")->check(CLI::PositiveNumber);
  run->callback([=] {
    try {
      CheckScenario(*name, *sets);  // every bad value is reported before anything starts
    } catch (const std::exception& e) {
      std::cerr << "alma scenario run: " << e.what() << "\n";
      throw cli::ExitCode(2);
    }
    RunOptions options;
    options.overrides = *sets;
    options.quiet = *quiet;
    options.plots = !*no_plots;
    options.wall_timeout_s = *timeout;
    options.out_dir = out->empty() ? "out/scenarios/" + planner::LoadScenario(*name, *sets).name : *out;
    RunOutcome r;
    try {
      r = RunScenario(*name, options);
    } catch (const std::exception& e) {
      std::cerr << "alma scenario run: " << e.what() << "\n";
      throw cli::ExitCode(2);
    }
    PrintTable(r.metrics);
    std::printf("  outputs in %s\n", options.out_dir.c_str());
    if (!r.success) throw cli::ExitCode(1);
  });

  auto* check = group->add_subcommand("check", "Validate a scenario and its overrides (no run)");
  auto cname = std::make_shared<std::string>();
  auto csets = std::make_shared<std::vector<std::string>>();
  check->add_option("scenario", *cname, "Scenario name or file")->required();
  check->add_option("--set", *csets, "Override: key=value")->take_all();
  check->callback([=] {
    try {
      CheckScenario(*cname, *csets);
    } catch (const std::exception& e) {
      std::cerr << "alma scenario check: " << e.what() << "\n";
      throw cli::ExitCode(2);
    }
    std::printf("%s: ok\n", cname->c_str());
  });
}

ALMA_CLI_COMMAND("", AddScenario);

}  // namespace
}  // namespace alma::scenario
