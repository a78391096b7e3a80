#include "alma/paths/data_dir.hpp"

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace fs = std::filesystem;

namespace alma::paths {
namespace {

bool HasConfig(const fs::path& dir) {
  std::error_code ec;
  return !dir.empty() && fs::is_directory(dir / "config", ec);
}

fs::path ExecutableDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

}  // namespace

std::string DataDir() {
  if (const char* env = std::getenv("ALMA_DATA_DIR"); env != nullptr && *env != '\0') return env;
  const fs::path exe_dir = ExecutableDir();
  if (!exe_dir.empty()) {
    const fs::path installed = (exe_dir.parent_path() / "share" / "alma").lexically_normal();
    if (HasConfig(installed)) return installed.string();
  }
  if (HasConfig(ALMA_PATHS_SOURCE_DIR)) return ALMA_PATHS_SOURCE_DIR;
  return ALMA_PATHS_INSTALL_DATA_DIR;
}

std::string ResolveDataPath(const std::string& path) {
  std::error_code ec;
  if (path.empty() || fs::path(path).is_absolute() || fs::exists(path, ec)) return path;
  const fs::path in_data = fs::path(DataDir()) / path;
  if (fs::exists(in_data, ec)) return in_data.string();
  return path;
}

std::string DefaultRobotUrdf() { return (fs::path(DataDir()) / "config" / "robot" / "alma_c.urdf").string(); }

}  // namespace alma::paths
