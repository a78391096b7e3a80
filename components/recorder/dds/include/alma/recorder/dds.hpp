#pragma once
// DDS side of `alma bag`: record any topic as raw CDR into MCAP, play a file back, decode known messages.
// No Fast DDS types in this header (the implementation includes them).
//
// Recorder: one participant with the runtime's transport (loopback + SHM, ALMA_DOMAIN_ID). Writers are found
// through the participant's discovery callbacks while it runs; for each selected topic a reader of a generic
// "raw CDR" type is created with the discovered type name and QoS compatible with the writer (reliable for
// reliable writers, transient-local for transient-local writers, keep-all history), so no sample is dropped on
// the recorder's side. The DDS callback only appends the payloads to a batch (one reused byte arena, no
// allocation once warmed up); a writer thread writes batches and flushes (chunk closed, fdatasync) every
// flush_interval. Zero loss needs the publishers' QoS too (docs/bag.md, "Zero loss").
#include "alma/recorder/mcap.hpp"

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace alma::recorder {

struct RecorderOptions {
  std::string path;                 ///< output MCAP file
  std::vector<std::string> topics;  ///< topics to record (empty with all = true: every topic)
  bool all = false;
  mcap::WriterOptions writer;       ///< compression, chunk size
  double flush_interval_s = 0.1;    ///< bounded interval between flushes (crash-safety guarantee)
  std::string participant_name = "alma_bag_record";
};

struct TopicStats {
  std::string topic, type;
  uint64_t received = 0;
  uint64_t lost = 0;      ///< samples DDS reported lost before the recorder's reader got them (upstream drops)
  uint64_t rejected = 0;  ///< samples the reader's history rejected (resource limits)
};

class Recorder {
 public:
  /// Opens the output file (throws std::runtime_error naming it when it cannot be created) and starts
  /// discovery and the writer thread. Topic names are checked (std::invalid_argument for an invalid name).
  explicit Recorder(const RecorderOptions& options);
  ~Recorder();  ///< Stop()
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Stops the readers, writes every queued message, the summary and closes the file. Idempotent.
  /// Throws std::runtime_error when writing failed (disk full, ...).
  void Stop();
  /// Per recorded topic: samples received so far.
  std::vector<TopicStats> Stats() const;
  /// Messages written to the file so far (after the writer thread processed them).
  uint64_t Written() const;
  /// Requested topics no writer was discovered for (yet).
  std::vector<std::string> MissingTopics() const;
  /// The first writer-thread error ("" when none); recording stops at an error.
  std::string Error() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

struct PlayOptions {
  std::string path;
  double rate = 1.0;                ///< time factor (2: twice as fast)
  std::vector<std::string> topics;  ///< only these (empty: all)
  bool loop = false;
  double wait_for_subscribers_s = 2.0;  ///< before the first message, wait up to this for every writer to match
  std::string participant_name = "alma_bag_play";
};

struct PlayResult {
  uint64_t published = 0;
  uint64_t refused = 0;
  size_t writers = 0;
};

/// Republishes a file's messages with their original timing (log times, scaled by 1 / rate) until the end (or
/// forever with loop) or until `*stop` becomes true. Throws std::runtime_error for an unreadable file, an
/// unknown topic filter, or a channel whose type cannot be republished.
PlayResult Play(const PlayOptions& options, const std::atomic<bool>* stop = nullptr);

/// Decodes a CDR payload of an alma message type (schema name, e.g. "alma::msg::JointState") into JSON text;
/// false (with `error`) for an unknown type or a payload that does not decode.
bool DecodeToJson(const std::string& type_name, const uint8_t* data, size_t size, std::string& json, std::string& error);

}  // namespace alma::recorder
