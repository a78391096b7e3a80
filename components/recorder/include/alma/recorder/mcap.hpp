#pragma once
// A small MCAP writer and reader (https://mcap.dev/spec, major version 0) for the parts alma uses: Header,
// Schema, Channel, Message, Chunk (CRC32; none, zstd or lz4), MessageIndex, DataEnd (data CRC), summary
// (Schema/Channel copies, Statistics, ChunkIndex), SummaryOffset, Footer (summary CRC). No DDS types here.
//
//   mcap::Writer w;  w.Open("run.mcap", {});
//   uint16_t s = w.AddSchema("alma::msg::Imu", "omgidl", idl_text);
//   uint16_t c = w.AddChannel(s, "/alma/imu", "cdr", {{"reliability", "best_effort"}});
//   w.Write({c, seq, log_ns, publish_ns, bytes, size});   w.Flush();  ...  w.Close();
//
// Crash safety: Flush() ends the open chunk, writes it with its message indexes and fdatasync()s, so a file
// cut anywhere after that keeps every message written before the flush readable (Scan() + Recover()).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace alma::recorder::mcap {

inline constexpr uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum class Opcode : uint8_t {
  kHeader = 0x01, kFooter = 0x02, kSchema = 0x03, kChannel = 0x04, kMessage = 0x05, kChunk = 0x06,
  kMessageIndex = 0x07, kChunkIndex = 0x08, kAttachment = 0x09, kAttachmentIndex = 0x0A, kStatistics = 0x0B,
  kMetadata = 0x0C, kMetadataIndex = 0x0D, kSummaryOffset = 0x0E, kDataEnd = 0x0F,
};

enum class Compression { kNone, kZstd, kLz4 };
/// "none"/"" , "zstd", "lz4" (throws std::invalid_argument naming the choices otherwise).
Compression CompressionFromName(const std::string& name);
const char* CompressionName(Compression c);  ///< as written in the Chunk record: "", "zstd", "lz4"

/// IEEE CRC-32 (the one MCAP uses). Crc32Update(Crc32Init(), ...) then Crc32Final().
inline uint32_t Crc32Init() { return 0xFFFFFFFFu; }
uint32_t Crc32Update(uint32_t state, const void* data, size_t size);
inline uint32_t Crc32Final(uint32_t state) { return state ^ 0xFFFFFFFFu; }
uint32_t Crc32(const void* data, size_t size);

struct Schema {
  uint16_t id = 0;
  std::string name;
  std::string encoding;
  std::string data;
};

struct Channel {
  uint16_t id = 0;
  uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;
  std::map<std::string, std::string> metadata;
};

struct Message {
  uint16_t channel_id = 0;
  uint32_t sequence = 0;
  uint64_t log_time = 0;      ///< ns (receive time)
  uint64_t publish_time = 0;  ///< ns (source timestamp)
  const uint8_t* data = nullptr;
  size_t size = 0;
};

struct Metadata {
  std::string name;
  std::map<std::string, std::string> metadata;
};

struct Statistics {
  uint64_t message_count = 0;
  uint16_t schema_count = 0;
  uint32_t channel_count = 0;
  uint32_t metadata_count = 0;
  uint32_t chunk_count = 0;
  uint64_t message_start_time = 0;
  uint64_t message_end_time = 0;
  std::map<uint16_t, uint64_t> channel_message_counts;
};

struct WriterOptions {
  Compression compression = Compression::kZstd;
  size_t chunk_size = 1u << 20;  ///< uncompressed bytes after which a chunk is closed
  int zstd_level = 1;
  bool sync = true;              ///< fdatasync() in Flush() (off: fflush only; for benchmarks of the format)
  std::string profile;           ///< Header.profile ("" : no well-known profile)
  std::string library = "alma-recorder 0.1";
};

/// Writes one MCAP file. Errors (open, write, disk full) throw std::runtime_error naming the path.
class Writer {
 public:
  Writer() = default;
  ~Writer();  ///< Close() if still open (errors swallowed; call Close() to see them)
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  void Open(const std::string& path, const WriterOptions& options);
  bool IsOpen() const { return file_ != nullptr; }
  /// Schema ids start at 1 (0 means "no schema" in MCAP). Written to the data section at once.
  uint16_t AddSchema(const std::string& name, const std::string& encoding, const std::string& data);
  uint16_t AddChannel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                      const std::map<std::string, std::string>& metadata);
  /// A Metadata record (name + string map) in the data section, indexed in the summary.
  void AddMetadata(const Metadata& metadata);
  /// Appends a message to the open chunk (closing it when it reaches chunk_size).
  void Write(const Message& message);
  /// Closes the open chunk, writes it and its message indexes, flushes (and syncs) the file.
  void Flush();
  /// Flush, DataEnd, summary, summary offsets, footer and magic; closes the file.
  void Close();

  const Statistics& Stats() const { return stats_; }
  uint64_t BytesWritten() const { return offset_; }
  const std::string& Path() const { return path_; }

 private:
  struct ChunkIndexEntry {
    uint64_t start_time, end_time, chunk_offset, chunk_length, index_length, compressed_size, uncompressed_size;
    std::map<uint16_t, uint64_t> index_offsets;
  };
  void Put(const void* data, size_t size);  // data section bytes (CRC'd)
  void WriteChunk();
  void Fail(const std::string& what);

  std::FILE* file_ = nullptr;
  std::string path_;
  WriterOptions options_;
  uint64_t offset_ = 0;
  uint32_t data_crc_ = Crc32Init();
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  Statistics stats_;
  std::vector<ChunkIndexEntry> chunk_indexes_;
  struct MetadataIndexEntry {
    uint64_t offset, length;
    std::string name;
  };
  std::vector<MetadataIndexEntry> metadata_indexes_;
  // open chunk
  std::vector<uint8_t> chunk_;
  std::vector<uint8_t> compressed_;
  std::vector<uint8_t> record_;
  uint64_t chunk_start_ = 0, chunk_end_ = 0;
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_index_;  // channel -> (log_time, offset)
};

/// What a sequential scan of a file found.
struct ScanResult {
  bool header_ok = false;   ///< leading magic and Header record read
  bool complete = false;    ///< DataEnd, summary, footer and trailing magic read and consistent
  std::string error;        ///< first problem found ("" when none), with the byte offset
  uint64_t valid_end = 0;   ///< offset just past the last record of the data section that was read intact
  uint64_t messages = 0;    ///< messages delivered to the callback
  uint64_t chunks = 0;
  bool data_crc_ok = false;     ///< DataEnd CRC matched (only when complete)
  bool summary_crc_ok = false;  ///< footer summary CRC matched (only when complete)
  bool indexes_ok = false;      ///< message indexes, chunk indexes and statistics agree with the data (complete)
  std::string profile, library;
  Statistics summary_statistics;  ///< from the summary (complete files)
};

struct Visitor {
  std::function<void(const Schema&)> schema;
  std::function<void(const Channel&)> channel;
  std::function<void(const Message&)> message;  ///< data valid only during the call
  std::function<void(const Metadata&)> metadata;
};

/// Reads the data section record by record (decompressing and CRC-checking chunks), then the summary and
/// footer, and checks them against what was read. Never throws on bad input: it stops at the first damaged or
/// truncated record and reports it; everything delivered before is intact.
ScanResult Scan(const uint8_t* data, size_t size, const Visitor& visitor);

/// A read-only memory map of a file; throws std::runtime_error naming the path when it cannot be read.
class MappedFile {
 public:
  explicit MappedFile(const std::string& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  const uint8_t* Data() const { return data_; }
  size_t Size() const { return size_; }

 private:
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
};

struct RecoverResult {
  ScanResult input;       ///< what the scan of the damaged file found
  uint64_t messages = 0;  ///< messages written to the output
};

/// Rewrites the readable part of `input` (typically cut by a crash) as a complete, indexed file `output`
/// (written to a temporary file and renamed; `output` may equal `input`). Throws std::runtime_error when the
/// input has no valid MCAP header or the output cannot be written.
RecoverResult Recover(const std::string& input, const std::string& output, const WriterOptions& options);

}  // namespace alma::recorder::mcap
