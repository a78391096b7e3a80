#pragma once
/// The scenario suite (issue 9, docs/scenarios.md "Suite"): a list of full-stack runs (a scenario and its
/// overrides) in `config/suites/chapter3.yaml`, run one after the other by `alma scenario suite`, and the results
/// table of the README regenerated from their metrics.json. No DDS here: the runs are child processes.
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace alma::scenario {

struct SuiteEntry {
  std::string id;                 ///< unique run name (output sub-directory)
  std::string scenario;           ///< built-in name or file
  std::vector<std::string> set;   ///< --set overrides
  std::string experiment;         ///< thesis section / figure, for the table
  bool fast = false;              ///< part of the fast subset (the default test command)
};

/// Reads and validates a suite file (every entry's scenario and overrides are checked too). Throws
/// std::invalid_argument naming the file and the entry.
std::vector<SuiteEntry> LoadSuite(const std::string& path);

/// A suite by file path or by built-in name (config/suites/<name>.yaml under the config root; default
/// `chapter3`). Throws std::invalid_argument when neither exists.
std::string SuitePath(const std::string& name_or_file);

/// One run's outcome for the table: its metrics.json (or null when the run produced none) and its exit code.
struct SuiteResult {
  SuiteEntry entry;
  nlohmann::json metrics;
  int exit_code = -1;
};

/// Markdown: one row per criterion of each run (run, experiment, criterion, measured value, threshold, pass) and
/// a column that says whether the run is in the fast subset.
std::string ResultsTable(const std::vector<SuiteResult>& results);

/// Replaces the text between the lines `<!-- scenario-suite:begin -->` and `<!-- scenario-suite:end -->` of
/// `file` with `text`. Throws std::runtime_error when the file or a marker is missing.
void ReplaceMarkedBlock(const std::string& file, const std::string& text);

}  // namespace alma::scenario
