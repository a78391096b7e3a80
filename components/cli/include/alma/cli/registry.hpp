#pragma once
// Registry of `alma` subcommands. Each component contributes its subcommands from its own cli/ folder:
//
//   #include "alma/cli/registry.hpp"
//   static void AddModelCommands(CLI::App& parent) { auto* cmd = parent.add_subcommand("model", "..."); ... }
//   ALMA_CLI_COMMAND("", AddModelCommands);        // top level: `alma model ...`
//   ALMA_CLI_COMMAND("bench", AddModelBench);      // under `alma bench`
//
// and lists the source in its CMakeLists.txt with alma_add_cli_sources(SOURCES ... LIBS ...).
// A command reports failure by throwing alma::cli::ExitCode(code) or CLI::RuntimeError(code).
#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace alma::cli {

using Registrar = std::function<void(CLI::App& parent)>;

struct Registration {
  std::string parent;  ///< "" for a top-level command, else the name of a top-level group ("bench").
  Registrar add;
};

/// All registrations, in static-initialisation order.
std::vector<Registration>& Registry();

struct RegisterCommand {
  RegisterCommand(std::string parent, Registrar add) { Registry().push_back({std::move(parent), std::move(add)}); }
};

/// Thrown by a subcommand to end `alma` with a given exit code (after printing its own message).
struct ExitCode : CLI::RuntimeError {
  explicit ExitCode(int code) : CLI::RuntimeError(code) {}
};

}  // namespace alma::cli

#define ALMA_CLI_CONCAT_INNER(a, b) a##b
#define ALMA_CLI_CONCAT(a, b) ALMA_CLI_CONCAT_INNER(a, b)
#define ALMA_CLI_COMMAND(parent, fn) \
  static const ::alma::cli::RegisterCommand ALMA_CLI_CONCAT(alma_cli_registration_, __LINE__){parent, fn}
