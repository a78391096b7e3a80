// `alma security init`: CA, per-component identities, governance and signed permissions (docs/security.md).
#include "alma/cli/registry.hpp"
#include "alma/runtime/security.hpp"

#include <iostream>
#include <memory>

namespace {

void AddSecurity(CLI::App& app) {
  auto* security = app.add_subcommand("security", "DDS Security: generate the CA, identities and permissions");
  security->require_subcommand(1);
  auto* init = security->add_subcommand(
      "init", "Generate a security directory with openssl: CA, identities (planner, wbc, estimator, joint_driver, "
              "sim, recorder, operator), signed governance and permissions");
  auto options = std::make_shared<alma::runtime::SecurityInitOptions>();
  options->out_dir = "alma_security";
  init->add_option("--out", options->out_dir, "Output directory")->capture_default_str();
  init->add_option("--days", options->validity_days, "Validity of certificates and permissions (days)")
      ->capture_default_str()
      ->check(CLI::Range(1, 36500));
  init->add_flag("--force", options->force, "Replace an existing CA in the output directory");
  init->callback([options] {
    try {
      alma::runtime::GenerateSecurityDir(*options);
    } catch (const std::exception& e) {
      std::cerr << "alma security init: " << e.what() << "\n";
      throw alma::cli::ExitCode(1);
    }
    std::cout << "security directory: " << options->out_dir << "\n";
    for (const auto& p : alma::runtime::DefaultPermissions()) {
      std::cout << "  " << p.identity << "/  publishes";
      if (p.publish.empty()) std::cout << " (no protected topic)";
      for (const auto& t : p.publish) std::cout << " " << t;
      std::cout << "; subscribes";
      if (p.subscribe.empty()) std::cout << " (no protected topic)";
      for (const auto& t : p.subscribe) std::cout << " " << t;
      std::cout << "\n";
    }
    std::cout << "use: ALMA_SECURITY_DIR=" << options->out_dir
              << " ALMA_SECURITY_IDENTITY=<identity> alma ..., or transport.security.dir in a launch file\n"
              << "keep ca.key.pem off the robot (it signs new identities)\n";
  });
}

}  // namespace

ALMA_CLI_COMMAND("", AddSecurity);
