// `alma scenario suite`: the suite file, the results table (docs/scenarios.md, "Suite").
#include "alma/scenario/suite.hpp"

#include "alma/planner/scenario.hpp"
#include "alma/scenario/stack.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

namespace alma::scenario {

namespace fs = std::filesystem;

std::string SuitePath(const std::string& name_or_file) {
  if (fs::exists(name_or_file) && fs::is_regular_file(name_or_file)) return name_or_file;
  const fs::path builtin = fs::path(planner::ConfigRoot()) / "suites" / (name_or_file + ".yaml");
  if (fs::exists(builtin)) return builtin.string();
  throw std::invalid_argument("no suite file '" + name_or_file + "' and no built-in suite " + builtin.string());
}

std::vector<SuiteEntry> LoadSuite(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(path + ": invalid YAML: " + e.what());
  }
  const YAML::Node runs = root["runs"];
  if (!runs || !runs.IsSequence() || runs.size() == 0)
    throw std::invalid_argument(path + ": key 'runs': expected a non-empty list of {id, scenario, set, experiment, fast}");
  std::vector<SuiteEntry> out;
  std::set<std::string> ids;
  for (size_t i = 0; i < runs.size(); ++i) {
    const std::string where = path + ": runs[" + std::to_string(i) + "]";
    const YAML::Node r = runs[i];
    if (!r.IsMap()) throw std::invalid_argument(where + ": expected a map");
    for (auto it = r.begin(); it != r.end(); ++it) {
      const std::string k = it->first.as<std::string>();
      if (k != "id" && k != "scenario" && k != "set" && k != "experiment" && k != "fast")
        throw std::invalid_argument(where + ": unknown key '" + k + "' (id, scenario, set, experiment, fast)");
    }
    SuiteEntry e;
    try {
      if (!r["id"] || !r["scenario"]) throw std::invalid_argument("needs 'id' and 'scenario'");
      e.id = r["id"].as<std::string>();
      e.scenario = r["scenario"].as<std::string>();
      if (r["experiment"]) e.experiment = r["experiment"].as<std::string>();
      if (r["fast"]) e.fast = r["fast"].as<bool>();
      if (const YAML::Node set = r["set"]) {
        if (!set.IsSequence()) throw std::invalid_argument("'set': expected a list of key=value");
        for (const auto& v : set) e.set.push_back(v.as<std::string>());
      }
    } catch (const YAML::Exception& ex) {
      throw std::invalid_argument(where + ": " + ex.what());
    } catch (const std::invalid_argument& ex) {
      throw std::invalid_argument(where + ": " + ex.what());
    }
    if (e.id.empty() || e.id.find_first_of("/ \t") != std::string::npos)
      throw std::invalid_argument(where + ": 'id' must be a non-empty name without '/' or spaces");
    if (!ids.insert(e.id).second) throw std::invalid_argument(where + ": duplicate id '" + e.id + "'");
    try {  // the scenario and its overrides, as `alma scenario run` would check them
      ReadStackSettings(LoadFullStackScenario(e.scenario, e.set, nullptr));
    } catch (const std::exception& ex) {
      throw std::invalid_argument(where + " (" + e.id + "): " + ex.what());
    }
    out.push_back(std::move(e));
  }
  return out;
}

namespace {

std::string Format(const nlohmann::json& v) {
  if (!v.is_number()) return "n/a";
  const double x = v.get<double>();
  if (std::isinf(x)) return x > 0 ? "never" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

}  // namespace

std::string ResultsTable(const std::vector<SuiteResult>& results) {
  std::ostringstream out;
  out << "| run | experiment | criterion | value | threshold | pass | subset |\n"
      << "| --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& r : results) {
    const std::string subset = r.entry.fast ? "fast" : "full";
    if (!r.metrics.is_object() || !r.metrics.contains("criteria")) {
      out << "| `" << r.entry.id << "` | " << r.entry.experiment << " | (no result, exit " << r.exit_code
          << ") | | | NO | " << subset << " |\n";
      continue;
    }
    bool first = true;
    for (const auto& c : r.metrics["criteria"]) {
      const bool measured = !c.contains("measured") || c["measured"].get<bool>();
      const std::string cmp = c.value("at_least", false) ? ">= " : "<= ";
      out << "| " << (first ? "`" + r.entry.id + "`" : "") << " | " << (first ? r.entry.experiment : "") << " | "
          << c.value("name", std::string()) << " | " << Format(c["value"]) << " | " << cmp
          << Format(c.value("threshold", nlohmann::json())) << " | "
          << (!measured ? "not measured" : (c.value("pass", false) ? "yes" : "**NO**")) << " | "
          << (first ? subset : "") << " |\n";
      first = false;
    }
  }
  return out.str();
}

void ReplaceMarkedBlock(const std::string& file, const std::string& text) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot read '" + file + "'");
  std::stringstream buf;
  buf << in.rdbuf();
  const std::string s = buf.str();
  const std::string begin = "<!-- scenario-suite:begin -->", end = "<!-- scenario-suite:end -->";
  const size_t b = s.find(begin), e = s.find(end);
  if (b == std::string::npos || e == std::string::npos || e < b)
    throw std::runtime_error("'" + file + "' has no '" + begin + "' ... '" + end + "' block");
  const std::string updated = s.substr(0, b + begin.size()) + "\n" + text + s.substr(e);
  std::ofstream o(file);
  o << updated;
  if (!o) throw std::runtime_error("cannot write '" + file + "'");
}

}  // namespace alma::scenario
