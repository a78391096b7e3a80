// Default file locations for the wbc CLI commands (the data dir: source tree or installed share/alma).
#include "wbc_paths.hpp"

#include "alma/paths/data_dir.hpp"

#include <string>

namespace alma::wbc::cli {
const char* DefaultUrdf() {
  static const std::string urdf = alma::paths::DefaultRobotUrdf();
  return urdf.c_str();
}
}  // namespace alma::wbc::cli
