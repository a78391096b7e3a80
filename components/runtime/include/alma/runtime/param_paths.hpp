#pragma once
// File paths in component parameters: as given when absolute or when they exist relative to the current directory,
// else relative to the directory of the file the parameters came from (a launch file or params file). So a launch
// file can name its world, URDF or scenario relative to itself and run from any directory (docs/runtime.md).
#include "alma/runtime/params.hpp"

#include <filesystem>
#include <string>

namespace alma::runtime {

inline std::string ResolveParamPath(const std::string& path, const Params& params) {
  namespace fs = std::filesystem;
  if (path.empty() || fs::path(path).is_absolute() || fs::exists(path)) return path;
  const fs::path beside = fs::path(params.Source()).parent_path() / path;
  return fs::exists(beside) ? beside.lexically_normal().string() : path;
}

}  // namespace alma::runtime
