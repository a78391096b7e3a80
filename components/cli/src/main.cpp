// `alma`: the project's one entry point (like `ros2`). Subcommands are registered by the components
// (see alma/cli/registry.hpp); this file only builds the command tree and runs it.
#include "alma/cli/registry.hpp"

#include <exception>
#include <iostream>
#include <map>

namespace alma::cli {
std::vector<Registration>& Registry() {
  static std::vector<Registration> registry;
  return registry;
}
}  // namespace alma::cli

int main(int argc, char** argv) {
  CLI::App app{"alma: contact-implicit MPC stack for the ALMA C legged manipulator", "alma"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "alma 0.1.0");

  // Groups that several components add to.
  std::map<std::string, CLI::App*> groups;
  groups["bench"] = app.add_subcommand("bench", "Benchmarks that print JSON (run in Release builds)");
  groups["bench"]->require_subcommand(1);

  for (const auto& registration : alma::cli::Registry()) {
    if (registration.parent.empty()) {
      registration.add(app);
      continue;
    }
    auto group = groups.find(registration.parent);
    if (group == groups.end()) {
      std::cerr << "alma: internal error: unknown command group '" << registration.parent << "'\n";
      return 70;
    }
    registration.add(*group->second);
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "alma: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
