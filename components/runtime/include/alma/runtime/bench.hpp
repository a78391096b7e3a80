#pragma once
// `alma bench dds`: JointState round trip between two processes, through the runtime's Publisher/Subscription
// and through plain Fast DDS (same participant QoS, same writer/reader QoS), interleaved in blocks in one run.
#include <cstdint>
#include <string>
#include <vector>

namespace alma::runtime {

struct DdsBenchOptions {
  std::string executable;     ///< `alma`, started as the echo side: `alma bench dds --pong --domain D`
  int domain_id = 0;
  int samples = 4000;         ///< round trips per path
  int warmup = 300;           ///< discarded round trips per path
  int block = 50;             ///< round trips per path before switching to the other path
  double timeout_s = 60.0;    ///< discovery/matching timeout
};

struct LatencyStats {
  double median_us = 0.0;
  double p99_us = 0.0;
  double mean_us = 0.0;
  double max_us = 0.0;
  size_t count = 0;
  size_t lost = 0;            ///< pings without reply within 1 s (re-sent)
};

struct DdsBenchResult {
  LatencyStats runtime;
  LatencyStats raw;
  double ratio_median = 0.0;  ///< runtime.median_us / raw.median_us
};

/// The ping side; spawns the echo process. Throws std::runtime_error on failure (no match, child died).
DdsBenchResult RunDdsBench(const DdsBenchOptions& options);
/// The echo side: answers pings on both paths until SIGINT/SIGTERM or stdin... until `lifetime_s` passes.
int RunDdsBenchPong(int domain_id, double lifetime_s);

/// Median and p-quantile helpers (sorted copy).
LatencyStats Summarize(std::vector<double> samples_us, size_t lost);

}  // namespace alma::runtime
