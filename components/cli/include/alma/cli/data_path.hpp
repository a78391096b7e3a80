#pragma once
// CLI11 transform for file arguments: a relative path that does not exist in the current directory is looked up
// in the data dir (alma::paths::DataDir(): the source tree, or share/alma of an installed tree), so
// `alma launch config/launch/x.yaml` works from any directory. Use before ->check(CLI::ExistingFile).
#include "alma/paths/data_dir.hpp"

#include <CLI/CLI.hpp>

#include <string>

namespace alma::cli {

inline CLI::Validator DataPath() {
  return CLI::Validator(
      [](std::string& path) {
        path = alma::paths::ResolveDataPath(path);
        return std::string();
      },
      "", "DataPath");
}

}  // namespace alma::cli
