#pragma once
namespace alma::wbc::cli {
/// config/robot/alma_c.urdf of the source tree.
const char* DefaultUrdf();
}  // namespace alma::wbc::cli
