#pragma once
// Summary of a bag for `alma bag info` and tests: per topic type, count, first/last log time, rate.
#include "alma/recorder/mcap.hpp"

#include <string>
#include <vector>

namespace alma::recorder {

struct TopicSummary {
  std::string topic, type, schema_encoding, message_encoding;
  std::map<std::string, std::string> metadata;
  uint64_t count = 0, first_ns = 0, last_ns = 0, bytes = 0;
  uint64_t sequence_gaps = 0;  ///< missing writer sequence numbers (single-writer topics)
  int64_t upstream_lost = -1;  ///< samples DDS reported lost before the recorder (metadata "alma_recorder"; -1: unknown)
  double RateHz() const {
    return count > 1 && last_ns > first_ns ? static_cast<double>(count - 1) * 1e9 / static_cast<double>(last_ns - first_ns)
                                           : 0.0;
  }
};

struct BagSummary {
  std::string path;
  uint64_t file_bytes = 0;
  mcap::ScanResult scan;
  std::vector<TopicSummary> topics;  ///< by channel id
  uint64_t start_ns = 0, end_ns = 0;
};

/// Reads the whole file (throws std::runtime_error when it cannot be opened); damage is reported in scan.
BagSummary Summarize(const std::string& path);

}  // namespace alma::recorder
