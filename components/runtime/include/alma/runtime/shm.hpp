#pragma once
// Fast DDS shared-memory files in /dev/shm (the same rules as `fastdds shm clean`): every segment or port has a
// lock file ("..._el" / "..._sl") that is locked while its owner process is alive. A zombie is a lock file
// nobody holds, with its segment (and, for ports, the "sem.*_mutex" semaphore).
#include <string>
#include <vector>

namespace alma::runtime {

/// Names (not paths) of every Fast DDS file in /dev/shm (fastrtps_*, sem.fastrtps_*, fast_datasharing_*).
std::vector<std::string> ListDdsShmFiles();
/// Names of the files of zombie segments and ports (owner gone).
std::vector<std::string> ZombieDdsShmFiles();
/// Removes zombie segments and ports; returns the number of files removed. Never touches live ones.
size_t CleanZombieDdsShm();

}  // namespace alma::runtime
