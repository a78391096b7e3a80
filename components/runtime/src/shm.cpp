// Fast DDS shared-memory housekeeping (same rules as `fastdds shm clean`).
#include "alma/runtime/shm.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdio>
#include <regex>

namespace alma::runtime {

namespace {
const char* kShmDir = "/dev/shm/";

std::vector<std::string> ListDir() {
  std::vector<std::string> names;
  DIR* dir = opendir(kShmDir);
  if (dir == nullptr) return names;
  while (dirent* entry = readdir(dir)) {
    const std::string name = entry->d_name;
    if (name == "." || name == "..") continue;
    names.push_back(name);
  }
  closedir(dir);
  return names;
}

bool IsLocked(const std::string& name) {
  const std::string path = kShmDir + name;
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;  // vanished: not held by anyone
  const bool locked = flock(fd, LOCK_EX | LOCK_NB) != 0;
  close(fd);  // releases our lock if we took it
  return locked;
}

// Lock files of segments ("fastrtps_<16 hex>_el") and ports ("fastrtps_port<N>_el"/"_sl"), and data-sharing
// segments ("fast_datasharing_<guid>_el").
const std::regex kSegmentLock("^(fastrtps_[0-9a-z]{16}|fast_datasharing_[0-9a-f._]+?)_el$");
const std::regex kPortLock("^(fastrtps_port[0-9]{1,5})_(el|sl)$");

// Files of zombie segments/ports: {lock file, segment file, (port mutex)}.
std::vector<std::string> Zombies(const std::vector<std::string>& names) {
  std::vector<std::string> out;
  std::smatch m;
  for (const auto& name : names) {
    if (std::regex_match(name, m, kSegmentLock)) {
      if (!IsLocked(name)) {
        out.push_back(name);
        out.push_back(m[1].str());
      }
    } else if (std::regex_match(name, m, kPortLock)) {
      if (!IsLocked(name)) {
        out.push_back(name);
        out.push_back(m[1].str());
        out.push_back("sem." + m[1].str() + "_mutex");
      }
    }
  }
  return out;
}
}  // namespace

std::vector<std::string> ListDdsShmFiles() {
  std::vector<std::string> out;
  for (const auto& name : ListDir()) {
    if (name.rfind("fastrtps_", 0) == 0 || name.rfind("sem.fastrtps_", 0) == 0 ||
        name.rfind("fast_datasharing_", 0) == 0 || name.rfind("sem.fast_datasharing_", 0) == 0) {
      out.push_back(name);
    }
  }
  return out;
}

std::vector<std::string> ZombieDdsShmFiles() {
  std::vector<std::string> present;
  for (const auto& name : Zombies(ListDir())) {
    if (access((kShmDir + name).c_str(), F_OK) == 0) present.push_back(name);
  }
  return present;
}

size_t CleanZombieDdsShm() {
  size_t removed = 0;
  for (const auto& name : Zombies(ListDir())) {
    if (std::remove((kShmDir + name).c_str()) == 0) ++removed;
  }
  return removed;
}

}  // namespace alma::runtime
