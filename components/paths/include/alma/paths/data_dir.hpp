#pragma once
/// Where the stack finds its data (config/, idl/, scripts/): the same code runs from the build tree and from an
/// installed tree (`cmake --install build --prefix P`, data in P/share/alma). See docs/deploy.md.
///
/// Lookup order of DataDir():
///   1. $ALMA_DATA_DIR, if set and non-empty;
///   2. <directory of the running executable>/../share/alma, if it holds config/ (an installed tree);
///   3. the source tree the binary was built from, if it still holds config/ (build-tree use);
///   4. <CMAKE_INSTALL_PREFIX>/share/alma (the configured install prefix).
#include <string>

namespace alma::paths {

/// The data directory (see the lookup order above); never empty.
std::string DataDir();

/// `path` itself when it is empty, absolute or exists relative to the current directory; otherwise
/// DataDir()/path when that exists; otherwise `path` unchanged (so the caller's error names what the user gave).
std::string ResolveDataPath(const std::string& path);

/// DataDir()/config/robot/alma_c.urdf: the ALMA C description, default robot of every component.
std::string DefaultRobotUrdf();

}  // namespace alma::paths
