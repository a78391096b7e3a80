#pragma once
// Component-test harness: isolated DDS domains, child processes with clean-up, polling with generous timeouts,
// and removal of the shared-memory segments a test run leaves behind (even when the test fails).
//
//   alma::runtime::testkit::ShmGuard shm;                    // cleans zombie segments on scope exit
//   auto transport = alma::runtime::testkit::IsolatedTransport();
//   Participant p("test", transport);
//   ComponentHost host(p, registry); host.Add({"talker", "demo_talker", params, "<test>"}); host.Start();
//   Subscription<JointState> sub(p, "/alma/demo/joint_state", QosProfile::kSensor);
//   ASSERT_TRUE(sub.WaitForCount(10, testkit::kGenerousTimeout));
#include "alma/runtime/participant.hpp"

#include <sys/types.h>

#include <chrono>
#include <functional>
#include <set>
#include <string>
#include <vector>

namespace alma::runtime::testkit {

/// This machine is noisy: waits in tests use this unless they have a reason not to.
inline constexpr std::chrono::milliseconds kGenerousTimeout{20000};

/// A domain id unique to this test process (20..219), also exported as ALMA_DOMAIN_ID so that child processes
/// (alma launch, alma topic) join it. Keeps concurrent test runs on one machine apart.
int IsolatedDomainId();
TransportConfig IsolatedTransport();

/// Polls `done` every `poll` until it returns true or `timeout` passes.
bool WaitUntil(const std::function<bool()>& done, std::chrono::milliseconds timeout = kGenerousTimeout,
               std::chrono::milliseconds poll = std::chrono::milliseconds(20));

/// Path of the built `alma` executable (ALMA_BINARY_DIR/bin/alma when the test is built by alma_add_gtest).
std::string AlmaExecutable();

/// A child process; the destructor sends SIGTERM, waits 10 s, then SIGKILL.
class ChildProcess {
 public:
  /// Starts argv[0] with the given arguments; stdout/stderr go to `output_file` when not empty.
  explicit ChildProcess(const std::vector<std::string>& argv, const std::string& output_file = "");
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  pid_t Pid() const { return pid_; }
  bool Running();
  void Signal(int signal);
  /// Waits for exit; returns the exit code, 128 + signal when killed by a signal, or -1 on timeout.
  int Wait(std::chrono::milliseconds timeout = kGenerousTimeout);

 private:
  pid_t pid_ = -1;
  int status_ = 0;
  bool exited_ = false;
};

/// Runs a command to completion and returns its exit code; its combined output goes to `output`.
int RunCommand(const std::vector<std::string>& argv, std::string* output = nullptr,
               std::chrono::milliseconds timeout = kGenerousTimeout);

/// Snapshot of /dev/shm Fast DDS files at construction; on destruction removes zombie segments (only those).
class ShmGuard {
 public:
  ShmGuard();
  ~ShmGuard();
  /// Fast DDS files that appeared since construction and are zombies (owner process gone).
  std::vector<std::string> NewZombies() const;
  /// Fast DDS files that appeared since construction (live or not).
  std::vector<std::string> NewFiles() const;

 private:
  std::set<std::string> before_;
};

}  // namespace alma::runtime::testkit
