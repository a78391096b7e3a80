#pragma once
/// `alma scenario run`: a scenario on the full stack in Bullet (docs/scenarios.md). Generates the world and launch
/// files into the output directory, validates them, runs every component composed in this process in lockstep,
/// monitors the simulator's truth and the estimator's output, and evaluates the scenario's full-stack criteria.
///
/// Output directory: world.yaml, launch.yaml (re-run with `alma launch DIR/launch.yaml --composed`),
/// run.mcap (every topic, alma bag), series.csv (time series), metrics.json ({"scenario", "success", "criteria": [{name, value, threshold, pass}],
/// "objects": [{id, final, target, estimate_error_max_rel}]}), and PNG plots when matplotlib is available.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace alma::scenario {

struct RunOptions {
  std::string out_dir = "out/scenario";
  std::vector<std::string> overrides;  ///< --set key=value
  double wall_timeout_s = 3600.0;      ///< give up (failure) after this much wall-clock time
  bool plots = true;
  bool quiet = false;
  bool record_bag = true;              ///< record every topic into DIR/run.mcap
};

struct RunOutcome {
  bool success = false;
  nlohmann::json metrics;
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
  uint64_t bag_messages = 0;  ///< messages written to run.mcap
  std::string bag_error;      ///< the recorder's first error ("" when none)
};

/// Throws planner::ScenarioError / runtime::ParamError for bad input (before anything starts).
RunOutcome RunScenario(const std::string& name_or_file, const RunOptions& options);

/// Checks a scenario and its overrides, and generates (but does not run) the stack's files. Throws on bad input.
void CheckScenario(const std::string& name_or_file, const std::vector<std::string>& overrides);

}  // namespace alma::scenario
