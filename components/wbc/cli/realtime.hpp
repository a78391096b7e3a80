#pragma once
// Benchmarks: run the measuring thread SCHED_FIFO (GUIDE section 5: cuts wake-up lateness; needs root or
// CAP_SYS_NICE) and lock memory, so that the worst case measures the algorithm rather than preemption.
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace alma::wbc::cli {

/// Returns "fifo:<priority>" on success or "other (<reason>)".
inline std::string TryRealtime(int priority = 50) {
  sched_param param{};
  param.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &param) != 0) {
    return std::string("other (") + std::strerror(errno) + ")";
  }
  mlockall(MCL_CURRENT | MCL_FUTURE);
  return "fifo:" + std::to_string(priority);
}

/// Back to SCHED_OTHER (after the measurement).
inline void LeaveRealtime() {
  sched_param param{};
  param.sched_priority = 0;
  sched_setscheduler(0, SCHED_OTHER, &param);
  munlockall();
}

}  // namespace alma::wbc::cli
