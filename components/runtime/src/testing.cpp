// Component-test harness (library alma_runtime_testing).
#include "alma/runtime/testing.hpp"

#include "alma/runtime/shm.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace alma::runtime::testkit {

int IsolatedDomainId() {
  static const int domain = [] {
    const int d = 20 + static_cast<int>(getpid() % 200);
    setenv("ALMA_DOMAIN_ID", std::to_string(d).c_str(), 1);
    return d;
  }();
  return domain;
}

TransportConfig IsolatedTransport() {
  TransportConfig config;
  config.domain_id = IsolatedDomainId();
  return config;
}

bool WaitUntil(const std::function<bool()>& done, std::chrono::milliseconds timeout, std::chrono::milliseconds poll) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    if (done()) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(poll);
  }
}

std::string AlmaExecutable() {
#ifdef ALMA_BINARY_DIR
  return std::string(ALMA_BINARY_DIR) + "/bin/alma";
#else
  if (const char* exe = std::getenv("ALMA_EXECUTABLE")) return exe;
  return "alma";
#endif
}

ChildProcess::ChildProcess(const std::vector<std::string>& args, const std::string& output_file) {
  if (args.empty()) throw std::invalid_argument("ChildProcess: empty command");
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (!output_file.empty()) {
    posix_spawn_file_actions_addopen(&actions, 1, output_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
  }
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t empty;
  sigemptyset(&empty);
  posix_spawnattr_setsigmask(&attr, &empty);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  const int err = posix_spawnp(&pid_, argv[0], &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (err != 0) throw std::runtime_error("cannot start " + args[0] + ": " + std::strerror(err));
}

ChildProcess::~ChildProcess() {
  if (Running()) {
    Signal(SIGTERM);
    if (Wait(std::chrono::milliseconds(10000)) == -1) {
      Signal(SIGKILL);
      Wait(std::chrono::milliseconds(5000));
    }
  }
}

bool ChildProcess::Running() {
  if (exited_ || pid_ <= 0) return false;
  const pid_t r = waitpid(pid_, &status_, WNOHANG);
  if (r == pid_) exited_ = true;
  return !exited_;
}

void ChildProcess::Signal(int signal) {
  if (Running()) kill(pid_, signal);
}

int ChildProcess::Wait(std::chrono::milliseconds timeout) {
  if (!WaitUntil([&] { return !Running(); }, timeout, std::chrono::milliseconds(10))) return -1;
  if (WIFEXITED(status_)) return WEXITSTATUS(status_);
  if (WIFSIGNALED(status_)) return 128 + WTERMSIG(status_);
  return -1;
}

int RunCommand(const std::vector<std::string>& argv, std::string* output, std::chrono::milliseconds timeout) {
  char path[] = "/tmp/alma_test_output_XXXXXX";
  const int fd = mkstemp(path);
  if (fd < 0) throw std::runtime_error("RunCommand: mkstemp failed");
  close(fd);
  int rc = -1;
  {
    ChildProcess child(argv, path);
    rc = child.Wait(timeout);
  }
  if (output != nullptr) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    *output = ss.str();
  }
  std::remove(path);
  return rc;
}

ShmGuard::ShmGuard() {
  for (const auto& f : ListDdsShmFiles()) before_.insert(f);
}

ShmGuard::~ShmGuard() { CleanZombieDdsShm(); }

std::vector<std::string> ShmGuard::NewZombies() const {
  std::vector<std::string> out;
  for (const auto& f : ZombieDdsShmFiles()) {
    if (before_.count(f) == 0) out.push_back(f);
  }
  return out;
}

std::vector<std::string> ShmGuard::NewFiles() const {
  std::vector<std::string> out;
  for (const auto& f : ListDdsShmFiles()) {
    if (before_.count(f) == 0) out.push_back(f);
  }
  return out;
}

}  // namespace alma::runtime::testkit
