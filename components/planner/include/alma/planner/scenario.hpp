#pragma once
/// Scenario files (config/scenarios/*.yaml, docs/scenarios.md): one experiment of the thesis' chapter 3 as data:
/// robot initial pose, objects, planner settings, run length and success criteria. Shared by `alma plan`
/// (planner's own model) and `alma scenario run` (full stack in Bullet). `--set key=value` overrides any value
/// with the same validation as the file.
#include "alma/planner/planner_config.hpp"

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace alma::planner {

/// Bad scenario input: the message names the file, the key path and what was expected.
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A success criterion: `metric` measured over the run compared with `threshold` (pass if value <= threshold,
/// or >= threshold when `at_least` is true). Metrics are documented in docs/scenarios.md.
struct Criterion {
  std::string name;
  std::string metric;   ///< e.g. object_final_error, max_penetration, max_pulling_force, landing_error
  std::string object;   ///< object id, when the metric is per object
  std::string contact;  ///< contact frame, when the metric is per contact point
  double threshold = 0;
  bool at_least = false;
  /// Time window [s] of the samples a full-stack metric looks at (`window: [from, to]`; default the whole run),
  /// e.g. which limb pushes before and after a gait switch.
  double window_start = 0;
  double window_end = std::numeric_limits<double>::infinity();
};

/// MPC run settings.
struct RunSettings {
  double duration = 4.0;      ///< simulated time [s]
  double mpc_rate = 60.0;     ///< re-planning rate [Hz]
  int iterations_per_update = 1;   ///< SLQ iterations per MPC cycle (real-time iteration)
  int initial_iterations = 30;     ///< iterations of the first, cold-started solve
  int restart_after_failed_line_searches = 3;  ///< MpcSettings: restart after this many in a row (0: never)
  int restart_iterations = 10;                 ///< iterations of such a restart
  int threads = 1;
  double plant_step = 0.001;  ///< integration step of the planner-model plant [s]
  /// Plant input: the plan's affine policy u_k + K_k (x - x*(t)) (true), or its feed-forward u_k only (false;
  /// the MPC's re-planning is then the only feedback, e.g. for impulsive throws where the LQ gains of the
  /// 60 Hz model applied at the plant rate are not a stabilising feedback).
  bool feedback = true;
  /// `run.sim` after the overrides, as YAML text: full-stack settings read (and validated) by `alma scenario run`.
  std::string sim_yaml;
};

struct Scenario {
  std::string name;
  std::string description;
  std::string file;   ///< where it was read from
  PlannerConfig planner;
  RunSettings run;
  std::vector<Criterion> criteria;
};

/// Reads a scenario by file path or by built-in name (config/scenarios/<name>.yaml), applies the overrides
/// A file may start from another scenario: `extends: <name|file>` takes that scenario's keys, merges the file's
/// own keys over them (maps key by key, lists and values replace) and applies the file's `set: [key=value, ...]`;
/// ("a.b.c=value"; list entries by index or by their `id`), validates everything. Relative paths inside the file
/// (robot.urdf) resolve against the project's config root. Throws ScenarioError.
Scenario LoadScenario(const std::string& name_or_file, const std::vector<std::string>& overrides = {});

/// The file of a scenario given by path or built-in name. Throws ScenarioError listing the built-ins.
std::string ScenarioFile(const std::string& name_or_file);

/// The directory with config/ (ALMA_CONFIG_DIR env, else the installed share dir, else the source tree).
std::string ConfigRoot();
/// Names of the built-in scenarios (files in config/scenarios), sorted.
std::vector<std::string> BuiltinScenarios();

}  // namespace alma::planner
