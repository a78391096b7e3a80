// Fast DDS shared-memory housekeeping (same rules as `fastdds shm clean`).
#include "alma/runtime/shm.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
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
const std::regex kPortSegment("^fastrtps_port[0-9]{1,5}$");

// /dev/shm files mapped by any process we can inspect (data-sharing segments have no lock file: a segment
// nobody maps is a zombie). Returns false when a process's maps could not be read, except pid 1 (the
// sandbox/init process, which never runs DDS).
bool MappedShmFiles(std::set<std::string>& mapped) {
  bool complete = true;
  DIR* proc = opendir("/proc");
  if (proc == nullptr) return false;
  while (dirent* entry = readdir(proc)) {
    if (entry->d_name[0] < '0' || entry->d_name[0] > '9') continue;
    std::ifstream maps(std::string("/proc/") + entry->d_name + "/maps");
    if (!maps) {
      if (std::strcmp(entry->d_name, "1") != 0 && access((std::string("/proc/") + entry->d_name).c_str(), F_OK) == 0) {
        complete = false;
      }
      continue;
    }
    std::string line;
    while (std::getline(maps, line)) {
      const auto pos = line.find(kShmDir);
      if (pos != std::string::npos) mapped.insert(line.substr(pos + std::strlen(kShmDir)));
    }
  }
  closedir(proc);
  return complete;
}

// Files of zombie segments/ports: {lock file, segment file, (port mutex)}.
std::vector<std::string> Zombies(const std::vector<std::string>& names) {
  std::vector<std::string> out;
  std::smatch m;
  std::set<std::string> mapped;
  bool mapped_known = false, mapped_complete = false;
  for (const auto& name : names) {
    // A port segment whose lock files are gone (its owner died and a lock was cleaned, or a sender created it):
    // a zombie when nobody maps it.
    if (std::regex_match(name, m, kPortSegment)) {
      if (access((kShmDir + name + "_el").c_str(), F_OK) == 0 || access((kShmDir + name + "_sl").c_str(), F_OK) == 0) {
        continue;  // handled through its lock file
      }
      if (!mapped_known) {
        mapped_complete = MappedShmFiles(mapped);
        mapped_known = true;
      }
      if (mapped_complete && mapped.count(name) == 0) {
        out.push_back(name);
        out.push_back("sem." + name + "_mutex");
      }
      continue;
    }
    if (name.rfind("fast_datasharing_", 0) == 0 && name.size() > 3 && name.compare(name.size() - 3, 3, "_el") != 0) {
      if (!mapped_known) {
        mapped_complete = MappedShmFiles(mapped);
        mapped_known = true;
      }
      // Only when every process could be inspected (root, or all processes ours).
      if (mapped_complete && mapped.count(name) == 0 && access((kShmDir + name + "_el").c_str(), F_OK) != 0) {
        out.push_back(name);
      }
      continue;
    }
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
