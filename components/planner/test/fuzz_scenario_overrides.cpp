// Fuzz target: scenario overrides (`alma plan <scenario> --set key=value`, outside input from the command line).
// Each input line is one override applied to the built-in door_push_arm scenario through the public LoadScenario
// API (parse, apply, validate the whole scenario). ScenarioError and other std::exception are clear errors;
// crashes, sanitizer reports and hangs are findings.
#include "alma/planner/scenario.hpp"

#include <cstdint>
#include <exception>
#include <sstream>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> overrides;
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  std::string line;
  while (std::getline(in, line) && overrides.size() < 16) overrides.push_back(line);
  try {
    const alma::planner::Scenario s = alma::planner::LoadScenario("door_push_arm", overrides);
    (void)s.name.size();
  } catch (const std::exception&) {
  }
  return 0;
}
