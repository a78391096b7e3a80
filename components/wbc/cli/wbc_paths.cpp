// Default file locations for the wbc CLI commands (the source-tree path is fixed at configure time).
#include "wbc_paths.hpp"

namespace alma::wbc::cli {
const char* DefaultUrdf() { return ALMA_WBC_DEFAULT_URDF; }
}  // namespace alma::wbc::cli
