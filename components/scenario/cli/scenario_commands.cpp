// `alma scenario run|list|check` (docs/scenarios.md).
#include "alma/cli/registry.hpp"
#include "alma/planner/scenario.hpp"
#include "alma/scenario/scenario_runner.hpp"
#include "alma/scenario/suite.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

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
  if (m.contains("bag"))
    std::printf("  recorded %llu messages into run.mcap%s%s\n", m["bag"]["messages"].get<unsigned long long>(),
                m["bag"]["error"].get<std::string>().empty() ? "" : ": ", m["bag"]["error"].get<std::string>().c_str());
}

/// Runs argv as a child process with stdout and stderr into `log`; returns its exit code (128 + signal).
int RunChild(const std::vector<std::string>& argv, const std::string& log) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) return 127;
  if (pid == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
      close(fd);
    }
    execv("/proc/self/exe", args.data());
    _exit(127);
  }
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return 127;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

void AddSuite(CLI::App* group) {
  auto* suite = group->add_subcommand(
      "suite", "Run a scenario suite (default: chapter3, the thesis' experiments) and write its results table");
  auto name = std::make_shared<std::string>("chapter3");
  auto out = std::make_shared<std::string>("out/suite");
  auto readme = std::make_shared<std::string>();
  auto only = std::make_shared<std::vector<std::string>>();
  auto fast = std::make_shared<bool>(false);
  auto bags = std::make_shared<bool>(false);
  auto timeout = std::make_shared<double>(1800.0);
  suite->add_option("suite", *name, "Built-in suite name (config/suites) or a suite YAML file");
  suite->add_option("--out", *out, "Output directory: one sub-directory per run, results.md, suite.json");
  suite->add_flag("--fast", *fast, "Only the runs marked fast (the default test command's subset)");
  suite->add_option("--only", *only, "Only these run ids")->delimiter(',');
  suite->add_option("--readme", *readme, "Rewrite the results block of this file (e.g. README.md)");
  suite->add_flag("--bags", *bags, "Record every run's topics into <run>/run.mcap (about 12 MB per simulated second)");
  suite->add_option("--timeout", *timeout, "Wall-clock limit per run in seconds")->check(CLI::PositiveNumber);
  suite->callback([=] {
    std::vector<SuiteEntry> entries;
    try {
      entries = LoadSuite(SuitePath(*name));
      for (const auto& id : *only) {
        bool found = false;
        for (const auto& e : entries) found = found || e.id == id;
        if (!found) throw std::invalid_argument("--only: no run '" + id + "' in the suite");
      }
    } catch (const std::exception& e) {
      std::cerr << "alma scenario suite: " << e.what() << "\n";
      throw cli::ExitCode(2);
    }
    std::vector<SuiteEntry> selected;
    for (const auto& e : entries) {
      const bool listed = only->empty() || std::find(only->begin(), only->end(), e.id) != only->end();
      if (listed && (!*fast || e.fast)) selected.push_back(e);
    }
    std::filesystem::create_directories(*out);
    std::vector<SuiteResult> results;
    bool all_pass = true;
    for (size_t i = 0; i < selected.size(); ++i) {
      const auto& e = selected[i];
      const std::string dir = *out + "/" + e.id;
      std::filesystem::remove_all(dir);
      std::vector<std::string> argv{"alma", "scenario", "run", e.scenario, "--out", dir, "--quiet", "--timeout",
                                    std::to_string(*timeout)};
      if (!*bags) argv.push_back("--no-bag");
      for (const auto& s : e.set) argv.insert(argv.end(), {"--set", s});
      std::printf("[%zu/%zu] %-36s ", i + 1, selected.size(), e.id.c_str());
      std::fflush(stdout);
      const auto t0 = std::chrono::steady_clock::now();
      SuiteResult r{e, nullptr, RunChild(argv, *out + "/" + e.id + ".log")};
      std::ifstream in(dir + "/metrics.json");
      if (in) {
        try {
          in >> r.metrics;
        } catch (const std::exception&) {
          r.metrics = nullptr;
        }
      }
      const bool pass = r.exit_code == 0 && r.metrics.is_object() && r.metrics.value("success", false);
      all_pass = all_pass && pass;
      std::printf("%s  (%.0f s wall)\n", pass ? "SUCCESS" : ("FAILED, exit " + std::to_string(r.exit_code)).c_str(),
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      std::fflush(stdout);
      results.push_back(std::move(r));
    }
    const std::string table = ResultsTable(results);
    std::ofstream(*out + "/results.md") << table;
    nlohmann::json summary = nlohmann::json::array();
    for (const auto& r : results)
      summary.push_back({{"id", r.entry.id}, {"scenario", r.entry.scenario}, {"set", r.entry.set},
                         {"fast", r.entry.fast}, {"exit_code", r.exit_code}, {"metrics", r.metrics}});
    std::ofstream(*out + "/suite.json") << summary.dump(2) << "\n";
    std::printf("%s\nresults in %s/results.md\n", table.c_str(), out->c_str());
    if (!readme->empty()) {
      try {
        ReplaceMarkedBlock(*readme, table);
        std::printf("results table written into %s\n", readme->c_str());
      } catch (const std::exception& e) {
        std::cerr << "alma scenario suite: " << e.what() << "\n";
        throw cli::ExitCode(2);
      }
    }
    if (!all_pass) throw cli::ExitCode(1);
  });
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
  auto no_bag = std::make_shared<bool>(false);
  auto timeout = std::make_shared<double>(3600.0);
  run->add_option("scenario", *name, "Built-in scenario name (alma scenario list) or a scenario YAML file")->required();
  run->add_option("--out", *out, "Output directory (default out/scenarios/<name>)");
  run->add_option("--set", *sets, "Override a scenario value: key=value (e.g. objects.door.stiffness=5)")->take_all();
  run->add_flag("--quiet,-q", *quiet, "No progress lines");
  run->add_flag("--no-plots", *no_plots, "Do not write PNG plots");
  run->add_flag("--no-bag", *no_bag, "Do not record the topics into DIR/run.mcap");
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
    options.record_bag = !*no_bag;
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

  AddSuite(group);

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
