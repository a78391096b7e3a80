// MCAP writer: data section with standalone Schema/Channel records and chunks, then the summary on Close().
#include "alma/recorder/mcap.hpp"

#include "bytes.hpp"
#include "compression.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace alma::recorder::mcap {

using detail::Builder;

namespace {

void SchemaRecord(Builder& b, const Schema& s) {
  const size_t r = b.BeginRecord(static_cast<uint8_t>(Opcode::kSchema));
  b.U16(s.id);
  b.Str(s.name);
  b.Str(s.encoding);
  b.Str(s.data);  // uint32 length + bytes
  b.EndRecord(r);
}

void ChannelRecord(Builder& b, const Channel& c) {
  const size_t r = b.BeginRecord(static_cast<uint8_t>(Opcode::kChannel));
  b.U16(c.id);
  b.U16(c.schema_id);
  b.Str(c.topic);
  b.Str(c.message_encoding);
  const size_t m = b.BeginU32Length();
  for (const auto& [k, v] : c.metadata) {
    b.Str(k);
    b.Str(v);
  }
  b.EndU32Length(m);
  b.EndRecord(r);
}

}  // namespace

Writer::~Writer() {
  if (file_ != nullptr) {
    try {
      Close();
    } catch (...) {
      if (file_ != nullptr) std::fclose(file_);
      file_ = nullptr;
    }
  }
}

void Writer::Fail(const std::string& what) {
  const std::string reason = std::strerror(errno);
  throw std::runtime_error("MCAP writer: " + what + " '" + path_ + "': " + reason);
}

void Writer::Open(const std::string& path, const WriterOptions& options) {
  if (file_ != nullptr) throw std::logic_error("MCAP writer: Open() on an open writer");
  path_ = path;
  options_ = options;
  if (options_.chunk_size < 1024) options_.chunk_size = 1024;
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) Fail("cannot create");
  offset_ = 0;
  data_crc_ = Crc32Init();
  schemas_.clear();
  channels_.clear();
  stats_ = Statistics{};
  chunk_indexes_.clear();
  metadata_indexes_.clear();
  chunk_.clear();
  chunk_index_.clear();
  chunk_.reserve(options_.chunk_size + (64u << 10));
  record_.clear();
  Builder b(record_);
  b.Raw(kMagic, sizeof(kMagic));
  const size_t r = b.BeginRecord(static_cast<uint8_t>(Opcode::kHeader));
  b.Str(options_.profile);
  b.Str(options_.library);
  b.EndRecord(r);
  Put(record_.data(), record_.size());
  Flush();
}

void Writer::Put(const void* data, size_t size) {
  if (size == 0) return;
  if (std::fwrite(data, 1, size, file_) != size) Fail("cannot write");
  data_crc_ = Crc32Update(data_crc_, data, size);
  offset_ += size;
}

uint16_t Writer::AddSchema(const std::string& name, const std::string& encoding, const std::string& data) {
  if (file_ == nullptr) throw std::logic_error("MCAP writer: AddSchema() before Open()");
  if (schemas_.size() >= 0xFFFE) throw std::runtime_error("MCAP writer: too many schemas in '" + path_ + "'");
  Schema s{static_cast<uint16_t>(schemas_.size() + 1), name, encoding, data};
  record_.clear();
  Builder b(record_);
  SchemaRecord(b, s);
  Put(record_.data(), record_.size());
  schemas_.push_back(std::move(s));
  stats_.schema_count = static_cast<uint16_t>(schemas_.size());
  return schemas_.back().id;
}

uint16_t Writer::AddChannel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata) {
  if (file_ == nullptr) throw std::logic_error("MCAP writer: AddChannel() before Open()");
  if (schema_id > schemas_.size()) throw std::invalid_argument("MCAP writer: unknown schema id for '" + topic + "'");
  if (channels_.size() >= 0xFFFF) throw std::runtime_error("MCAP writer: too many channels in '" + path_ + "'");
  Channel c{static_cast<uint16_t>(channels_.size()), schema_id, topic, message_encoding, metadata};
  record_.clear();
  Builder b(record_);
  ChannelRecord(b, c);
  Put(record_.data(), record_.size());
  channels_.push_back(std::move(c));
  stats_.channel_count = static_cast<uint32_t>(channels_.size());
  return channels_.back().id;
}

void Writer::AddMetadata(const Metadata& metadata) {
  if (file_ == nullptr) throw std::logic_error("MCAP writer: AddMetadata() before Open()");
  record_.clear();
  Builder b(record_);
  const size_t r = b.BeginRecord(static_cast<uint8_t>(Opcode::kMetadata));
  b.Str(metadata.name);
  const size_t m = b.BeginU32Length();
  for (const auto& [k, v] : metadata.metadata) {
    b.Str(k);
    b.Str(v);
  }
  b.EndU32Length(m);
  b.EndRecord(r);
  metadata_indexes_.push_back({offset_, record_.size(), metadata.name});
  Put(record_.data(), record_.size());
  ++stats_.metadata_count;
}

void Writer::Write(const Message& m) {
  if (file_ == nullptr) throw std::logic_error("MCAP writer: Write() before Open()");
  if (m.channel_id >= channels_.size()) throw std::invalid_argument("MCAP writer: unknown channel id");
  if (chunk_index_.empty()) {
    chunk_start_ = chunk_end_ = m.log_time;
  } else {
    chunk_start_ = std::min(chunk_start_, m.log_time);
    chunk_end_ = std::max(chunk_end_, m.log_time);
  }
  chunk_index_[m.channel_id].emplace_back(m.log_time, chunk_.size());
  Builder b(chunk_);
  b.U8(static_cast<uint8_t>(Opcode::kMessage));
  b.U64(2 + 4 + 8 + 8 + m.size);
  b.U16(m.channel_id);
  b.U32(m.sequence);
  b.U64(m.log_time);
  b.U64(m.publish_time);
  b.Raw(m.data, m.size);
  if (stats_.message_count == 0) {
    stats_.message_start_time = stats_.message_end_time = m.log_time;
  } else {
    stats_.message_start_time = std::min(stats_.message_start_time, m.log_time);
    stats_.message_end_time = std::max(stats_.message_end_time, m.log_time);
  }
  ++stats_.message_count;
  ++stats_.channel_message_counts[m.channel_id];
  if (chunk_.size() >= options_.chunk_size) WriteChunk();
}

void Writer::WriteChunk() {
  if (chunk_index_.empty()) return;
  detail::Compress(options_.compression, options_.zstd_level, chunk_, compressed_);
  ChunkIndexEntry entry{};
  entry.start_time = chunk_start_;
  entry.end_time = chunk_end_;
  entry.chunk_offset = offset_;
  entry.compressed_size = compressed_.size();
  entry.uncompressed_size = chunk_.size();
  record_.clear();
  Builder b(record_);
  const size_t r = b.BeginRecord(static_cast<uint8_t>(Opcode::kChunk));
  b.U64(chunk_start_);
  b.U64(chunk_end_);
  b.U64(chunk_.size());
  b.U32(Crc32(chunk_.data(), chunk_.size()));
  b.Str(CompressionName(options_.compression));
  b.U64(compressed_.size());
  record_.insert(record_.end(), compressed_.begin(), compressed_.end());
  b.EndRecord(r);
  entry.chunk_length = record_.size();
  // Message indexes follow the chunk, one per channel in it.
  uint64_t index_offset = offset_ + record_.size();
  const size_t index_start = record_.size();
  for (const auto& [channel, entries] : chunk_index_) {
    entry.index_offsets[channel] = index_offset + (record_.size() - index_start);
    const size_t ir = b.BeginRecord(static_cast<uint8_t>(Opcode::kMessageIndex));
    b.U16(channel);
    b.U32(static_cast<uint32_t>(entries.size() * 16));
    for (const auto& [time, off] : entries) {
      b.U64(time);
      b.U64(off);
    }
    b.EndRecord(ir);
  }
  entry.index_length = record_.size() - index_start;
  Put(record_.data(), record_.size());
  chunk_indexes_.push_back(std::move(entry));
  ++stats_.chunk_count;
  chunk_.clear();
  for (auto& [channel, entries] : chunk_index_) entries.clear();
  chunk_index_.clear();
}

void Writer::Flush() {
  if (file_ == nullptr) return;
  WriteChunk();
  if (std::fflush(file_) != 0) Fail("cannot flush");
  if (options_.sync && ::fdatasync(fileno(file_)) != 0) Fail("cannot sync");
}

void Writer::Close() {
  if (file_ == nullptr) return;
  WriteChunk();
  record_.clear();
  {
    Builder b(record_);
    const size_t r = b.BeginRecord(static_cast<uint8_t>(Opcode::kDataEnd));
    b.U32(Crc32Final(data_crc_));
    b.EndRecord(r);
  }
  Put(record_.data(), record_.size());

  const uint64_t summary_start = offset_;
  record_.clear();
  Builder b(record_);
  struct Group {
    Opcode opcode;
    uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](Opcode op, size_t begin) {
    if (record_.size() > begin) groups.push_back({op, summary_start + begin, record_.size() - begin});
  };
  size_t begin = record_.size();
  for (const auto& s : schemas_) SchemaRecord(b, s);
  group(Opcode::kSchema, begin);
  begin = record_.size();
  for (const auto& c : channels_) ChannelRecord(b, c);
  group(Opcode::kChannel, begin);
  begin = record_.size();
  {
    const size_t r = b.BeginRecord(static_cast<uint8_t>(Opcode::kStatistics));
    b.U64(stats_.message_count);
    b.U16(stats_.schema_count);
    b.U32(stats_.channel_count);
    b.U32(0);  // attachments
    b.U32(stats_.metadata_count);
    b.U32(stats_.chunk_count);
    b.U64(stats_.message_start_time);
    b.U64(stats_.message_end_time);
    const size_t m = b.BeginU32Length();
    for (const auto& [channel, count] : stats_.channel_message_counts) {
      b.U16(channel);
      b.U64(count);
    }
    b.EndU32Length(m);
    b.EndRecord(r);
  }
  group(Opcode::kStatistics, begin);
  begin = record_.size();
  for (const auto& ci : chunk_indexes_) {
    const size_t r = b.BeginRecord(static_cast<uint8_t>(Opcode::kChunkIndex));
    b.U64(ci.start_time);
    b.U64(ci.end_time);
    b.U64(ci.chunk_offset);
    b.U64(ci.chunk_length);
    const size_t m = b.BeginU32Length();
    for (const auto& [channel, off] : ci.index_offsets) {
      b.U16(channel);
      b.U64(off);
    }
    b.EndU32Length(m);
    b.U64(ci.index_length);
    b.Str(CompressionName(options_.compression));
    b.U64(ci.compressed_size);
    b.U64(ci.uncompressed_size);
    b.EndRecord(r);
  }
  group(Opcode::kChunkIndex, begin);
  begin = record_.size();
  for (const auto& mi : metadata_indexes_) {
    const size_t r = b.BeginRecord(static_cast<uint8_t>(Opcode::kMetadataIndex));
    b.U64(mi.offset);
    b.U64(mi.length);
    b.Str(mi.name);
    b.EndRecord(r);
  }
  group(Opcode::kMetadataIndex, begin);
  const uint64_t summary_offset_start = summary_start + record_.size();
  for (const auto& g : groups) {
    const size_t r = b.BeginRecord(static_cast<uint8_t>(Opcode::kSummaryOffset));
    b.U8(static_cast<uint8_t>(g.opcode));
    b.U64(g.start);
    b.U64(g.length);
    b.EndRecord(r);
  }
  // Footer: the summary CRC covers the summary, the summary offsets and the footer up to summary_crc.
  b.U8(static_cast<uint8_t>(Opcode::kFooter));
  b.U64(8 + 8 + 4);
  b.U64(summary_start);
  b.U64(summary_offset_start);
  b.U32(Crc32(record_.data(), record_.size()));
  b.Raw(kMagic, sizeof(kMagic));
  if (std::fwrite(record_.data(), 1, record_.size(), file_) != record_.size()) Fail("cannot write");
  offset_ += record_.size();
  if (std::fflush(file_) != 0) Fail("cannot flush");
  if (options_.sync && ::fdatasync(fileno(file_)) != 0) Fail("cannot sync");
  std::FILE* f = file_;
  file_ = nullptr;
  if (std::fclose(f) != 0) Fail("cannot close");
}

}  // namespace alma::recorder::mcap
