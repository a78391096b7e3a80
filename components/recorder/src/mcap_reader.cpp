// MCAP reader: a bounds-checked sequential scan of the data section and a check of the summary against it.
#include "alma/recorder/mcap.hpp"

#include "bytes.hpp"
#include "compression.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <set>
#include <stdexcept>

namespace alma::recorder::mcap {

using detail::Cursor;

namespace {

struct ChunkSeen {
  uint64_t offset = 0, length = 0, start = 0, end = 0, compressed = 0, uncompressed = 0, messages = 0;
  std::string compression;
  std::map<uint64_t, std::pair<uint16_t, uint64_t>> message_at;  // offset in chunk -> (channel, log_time)
  std::map<uint16_t, uint64_t> index_offsets;                     // channel -> MessageIndex record offset
  uint64_t index_entries = 0, index_length = 0;
  bool index_ok = true;
};

bool ParseSchema(Cursor c, Schema& s) {
  s.id = c.U16();
  s.name = c.Str();
  s.encoding = c.Str();
  s.data = c.Str();
  return c.ok;
}

bool ParseChannel(Cursor c, Channel& ch) {
  ch.id = c.U16();
  ch.schema_id = c.U16();
  ch.topic = c.Str();
  ch.message_encoding = c.Str();
  Cursor m = c.Sub(c.U32());
  ch.metadata.clear();
  while (c.ok && m.ok && m.Left() > 0) {
    std::string k = m.Str();
    std::string v = m.Str();
    if (m.ok) ch.metadata[k] = v;
  }
  return c.ok && m.ok;
}

bool ParseMessage(Cursor c, Message& m) {
  m.channel_id = c.U16();
  m.sequence = c.U32();
  m.log_time = c.U64();
  m.publish_time = c.U64();
  m.data = c.Pos();
  m.size = c.Left();
  return c.ok;
}

std::string At(uint64_t offset) { return " at byte " + std::to_string(offset); }

}  // namespace

ScanResult Scan(const uint8_t* data, size_t size, const Visitor& visitor) {
  ScanResult out;
  if (size < sizeof(kMagic) || std::memcmp(data, kMagic, sizeof(kMagic)) != 0) {
    out.error = size < sizeof(kMagic) ? "file too short for the MCAP magic" : "not an MCAP file (bad magic)";
    return out;
  }
  std::map<uint16_t, Schema> schemas;
  std::map<uint16_t, Channel> channels;
  std::map<uint16_t, uint64_t> counts;
  std::vector<ChunkSeen> chunks;
  uint64_t first_time = ~0ull, last_time = 0;
  std::vector<uint8_t> buffer;
  bool saw_data_end = false;
  uint64_t data_end_offset = 0;
  uint32_t data_crc_expected = 0;
  std::vector<std::pair<uint64_t, uint64_t>> metadata_seen;  // (offset, length) of Metadata records

  auto deliver_schema = [&](const Schema& s, uint64_t off) -> bool {
    if (s.id == 0) {
      out.error = "schema with the reserved id 0" + At(off);
      return false;
    }
    auto it = schemas.find(s.id);
    if (it != schemas.end()) {
      if (it->second.name != s.name || it->second.data != s.data) {
        out.error = "schema id " + std::to_string(s.id) + " redefined differently" + At(off);
        return false;
      }
      return true;
    }
    schemas[s.id] = s;
    if (visitor.schema) visitor.schema(s);
    return true;
  };
  auto deliver_channel = [&](const Channel& c, uint64_t off) -> bool {
    if (c.schema_id != 0 && schemas.count(c.schema_id) == 0) {
      out.error = "channel '" + c.topic + "' refers to unknown schema " + std::to_string(c.schema_id) + At(off);
      return false;
    }
    auto it = channels.find(c.id);
    if (it != channels.end()) {
      if (it->second.topic != c.topic || it->second.schema_id != c.schema_id) {
        out.error = "channel id " + std::to_string(c.id) + " redefined differently" + At(off);
        return false;
      }
      return true;
    }
    channels[c.id] = c;
    if (visitor.channel) visitor.channel(c);
    return true;
  };
  auto check_message = [&](const Message& m, uint64_t off) -> bool {
    if (channels.count(m.channel_id) == 0) {
      out.error = "message on unknown channel " + std::to_string(m.channel_id) + At(off);
      return false;
    }
    return true;
  };
  auto deliver_message = [&](const Message& m) {
    ++counts[m.channel_id];
    first_time = std::min(first_time, m.log_time);
    last_time = std::max(last_time, m.log_time);
    ++out.messages;
    if (visitor.message) visitor.message(m);
  };

  // Leading magic and Header.
  uint64_t pos = sizeof(kMagic);
  auto read_record_head = [&](uint8_t& op, uint64_t& len) -> bool {
    if (size - pos < 9) {
      out.error = "truncated record header" + At(pos);
      return false;
    }
    op = data[pos];
    std::memcpy(&len, data + pos + 1, 8);
    if (len > size - pos - 9) {
      out.error = "truncated record (opcode " + std::to_string(op) + ", length " + std::to_string(len) + ")" + At(pos);
      return false;
    }
    return true;
  };
  {
    uint8_t op;
    uint64_t len;
    if (!read_record_head(op, len)) return out;
    if (op != static_cast<uint8_t>(Opcode::kHeader)) {
      out.error = "first record is not a Header" + At(pos);
      return out;
    }
    Cursor c(data + pos + 9, len);
    out.profile = c.Str();
    out.library = c.Str();
    if (!c.ok) {
      out.error = "malformed Header" + At(pos);
      return out;
    }
    out.header_ok = true;
    pos += 9 + len;
    out.valid_end = pos;
  }

  // Data section.
  while (pos < size) {
    uint8_t op;
    uint64_t len;
    if (!read_record_head(op, len)) return out;
    const uint64_t rec = pos;
    Cursor body(data + pos + 9, len);
    const auto opcode = static_cast<Opcode>(op);
    if (opcode == Opcode::kDataEnd) {
      data_crc_expected = body.U32();
      if (!body.ok) {
        out.error = "malformed DataEnd" + At(rec);
        return out;
      }
      saw_data_end = true;
      data_end_offset = rec;
      pos += 9 + len;
      break;
    }
    if (opcode == Opcode::kFooter || opcode == Opcode::kHeader) {
      out.error = std::string(opcode == Opcode::kFooter ? "Footer" : "second Header") + " inside the data section" +
                  At(rec);
      return out;
    }
    if (opcode == Opcode::kSchema) {
      Schema s;
      if (!ParseSchema(body, s)) {
        out.error = "malformed Schema" + At(rec);
        return out;
      }
      if (!deliver_schema(s, rec)) return out;
    } else if (opcode == Opcode::kChannel) {
      Channel c;
      if (!ParseChannel(body, c)) {
        out.error = "malformed Channel" + At(rec);
        return out;
      }
      if (!deliver_channel(c, rec)) return out;
    } else if (opcode == Opcode::kMessage) {
      Message m;
      if (!ParseMessage(body, m)) {
        out.error = "malformed Message" + At(rec);
        return out;
      }
      if (!check_message(m, rec)) return out;
      deliver_message(m);
    } else if (opcode == Opcode::kChunk) {
      ChunkSeen seen;
      seen.offset = rec;
      seen.length = 9 + len;
      seen.start = body.U64();
      seen.end = body.U64();
      seen.uncompressed = body.U64();
      const uint32_t crc = body.U32();
      seen.compression = body.Str();
      seen.compressed = body.U64();
      if (!body.ok || seen.compressed != body.Left()) {
        out.error = "malformed Chunk" + At(rec);
        return out;
      }
      std::string why;
      if (!detail::Decompress(seen.compression, body.Pos(), body.Left(), seen.uncompressed, buffer, why)) {
        out.error = "damaged Chunk (" + why + ")" + At(rec);
        return out;
      }
      if (crc != 0 && Crc32(buffer.data(), buffer.size()) != crc) {
        out.error = "Chunk CRC mismatch" + At(rec);
        return out;
      }
      // Validate the whole chunk before delivering any of it.
      struct Inner {
        Opcode op;
        size_t offset;
        Schema s;
        Channel c;
        Message m;
      };
      std::vector<Inner> inner;
      std::map<uint16_t, Channel> pending_channels;
      std::set<uint16_t> pending_schemas;
      size_t ip = 0;
      while (ip < buffer.size()) {
        if (buffer.size() - ip < 9) {
          out.error = "Chunk records end inside a record header" + At(rec);
          return out;
        }
        const uint8_t iop = buffer[ip];
        uint64_t ilen;
        std::memcpy(&ilen, buffer.data() + ip + 1, 8);
        if (ilen > buffer.size() - ip - 9) {
          out.error = "Chunk record overruns the chunk" + At(rec);
          return out;
        }
        Cursor ib(buffer.data() + ip + 9, ilen);
        Inner r{static_cast<Opcode>(iop), ip, {}, {}, {}};
        bool ok = true;
        if (r.op == Opcode::kMessage) {
          ok = ParseMessage(ib, r.m);
          if (ok && channels.count(r.m.channel_id) == 0 && pending_channels.count(r.m.channel_id) == 0) {
            out.error = "message on unknown channel " + std::to_string(r.m.channel_id) + " in the Chunk" + At(rec);
            return out;
          }
        } else if (r.op == Opcode::kSchema) {
          ok = ParseSchema(ib, r.s);
          pending_schemas.insert(r.s.id);
        } else if (r.op == Opcode::kChannel) {
          ok = ParseChannel(ib, r.c);
          pending_channels[r.c.id] = r.c;
        } else if (iop == static_cast<uint8_t>(Opcode::kChunk) || iop == static_cast<uint8_t>(Opcode::kDataEnd) ||
                   iop == static_cast<uint8_t>(Opcode::kFooter) || iop == static_cast<uint8_t>(Opcode::kHeader)) {
          ok = false;
        }
        if (!ok) {
          out.error = "malformed record (opcode " + std::to_string(iop) + ") inside the Chunk" + At(rec);
          return out;
        }
        inner.push_back(std::move(r));
        ip += 9 + ilen;
      }
      for (const auto& r : inner) {
        if (r.op == Opcode::kSchema) {
          if (!deliver_schema(r.s, rec)) return out;
        } else if (r.op == Opcode::kChannel) {
          if (!deliver_channel(r.c, rec)) return out;
        } else if (r.op == Opcode::kMessage) {
          if (r.m.log_time < seen.start || r.m.log_time > seen.end) seen.index_ok = false;
          seen.message_at[r.offset] = {r.m.channel_id, r.m.log_time};
          ++seen.messages;
          deliver_message(r.m);
        }
      }
      ++out.chunks;
      chunks.push_back(std::move(seen));
    } else if (opcode == Opcode::kMetadata) {
      Metadata md;
      md.name = body.Str();
      Cursor m = body.Sub(body.U32());
      while (body.ok && m.ok && m.Left() > 0) {
        std::string k = m.Str();
        std::string v = m.Str();
        if (m.ok) md.metadata[k] = v;
      }
      if (!body.ok || !m.ok) {
        out.error = "malformed Metadata" + At(rec);
        return out;
      }
      metadata_seen.emplace_back(rec, 9 + len);
      if (visitor.metadata) visitor.metadata(md);
    } else if (opcode == Opcode::kMessageIndex) {
      const uint16_t channel = body.U16();
      Cursor entries = body.Sub(body.U32());
      if (!body.ok || entries.Left() % 16 != 0) {
        out.error = "malformed MessageIndex" + At(rec);
        return out;
      }
      if (chunks.empty()) {
        out.error = "MessageIndex before any Chunk" + At(rec);
        return out;
      }
      ChunkSeen& last = chunks.back();
      last.index_offsets[channel] = rec;
      last.index_length = rec + 9 + len - (last.offset + last.length);
      while (entries.Left() > 0) {
        const uint64_t t = entries.U64();
        const uint64_t o = entries.U64();
        auto it = last.message_at.find(o);
        if (it == last.message_at.end() || it->second.first != channel || it->second.second != t) last.index_ok = false;
        ++last.index_entries;
      }
    }
    // Other records (attachments, metadata, indexes of them, unknown opcodes) are skipped, as the spec asks.
    pos += 9 + len;
    out.valid_end = pos;
  }
  if (!saw_data_end) {
    if (out.error.empty()) out.error = "file ends without DataEnd/Footer (truncated)" + At(size);
    return out;
  }
  const bool data_crc_ok =
      data_crc_expected == 0 || Crc32(data, static_cast<size_t>(data_end_offset)) == data_crc_expected;

  // Summary section, summary offsets, footer, magic.
  const uint64_t summary_start_seen = pos;
  Statistics stats;
  bool have_stats = false;
  struct ChunkIndexSeen {
    uint64_t start, end, offset, length, index_length, compressed, uncompressed;
    std::string compression;
    std::map<uint16_t, uint64_t> index_offsets;
  };
  std::vector<ChunkIndexSeen> chunk_indexes;
  std::vector<std::pair<uint64_t, uint64_t>> metadata_indexes;
  std::map<uint16_t, std::string> summary_schema_names;
  std::map<uint16_t, std::string> summary_channel_topics;
  bool summary_ok = true;
  uint64_t summary_offset_start_seen = 0;
  while (true) {
    uint8_t op;
    uint64_t len;
    if (!read_record_head(op, len)) return out;
    const uint64_t rec = pos;
    Cursor body(data + pos + 9, len);
    const auto opcode = static_cast<Opcode>(op);
    if (opcode == Opcode::kFooter) {
      const uint64_t summary_start = body.U64();
      const uint64_t summary_offset_start = body.U64();
      const uint32_t summary_crc = body.U32();
      if (!body.ok) {
        out.error = "malformed Footer" + At(rec);
        return out;
      }
      pos += 9 + len;
      if (size - pos != sizeof(kMagic) || std::memcmp(data + pos, kMagic, sizeof(kMagic)) != 0) {
        out.error = "missing or misplaced trailing magic" + At(pos);
        return out;
      }
      if (summary_start != 0 && summary_start != summary_start_seen) {
        out.error = "Footer summary_start " + std::to_string(summary_start) + " != " +
                    std::to_string(summary_start_seen);
        return out;
      }
      if (summary_offset_start != 0 && summary_offset_start != summary_offset_start_seen) summary_ok = false;
      const uint64_t crc_from = summary_start != 0 ? summary_start : rec;
      out.summary_crc_ok =
          summary_crc == 0 || Crc32(data + crc_from, static_cast<size_t>(rec + 9 + 16 - crc_from)) == summary_crc;
      break;
    }
    if (opcode == Opcode::kSchema) {
      Schema s;
      if (!ParseSchema(body, s)) summary_ok = false;
      summary_schema_names[s.id] = s.name;
    } else if (opcode == Opcode::kChannel) {
      Channel c;
      if (!ParseChannel(body, c)) summary_ok = false;
      summary_channel_topics[c.id] = c.topic;
    } else if (opcode == Opcode::kStatistics) {
      stats.message_count = body.U64();
      stats.schema_count = body.U16();
      stats.channel_count = body.U32();
      body.U32();  // attachments
      stats.metadata_count = body.U32();
      stats.chunk_count = body.U32();
      stats.message_start_time = body.U64();
      stats.message_end_time = body.U64();
      Cursor m = body.Sub(body.U32());
      while (body.ok && m.ok && m.Left() > 0) {
        const uint16_t ch = m.U16();
        stats.channel_message_counts[ch] = m.U64();
      }
      if (!body.ok || !m.ok) summary_ok = false;
      have_stats = true;
    } else if (opcode == Opcode::kChunkIndex) {
      ChunkIndexSeen ci;
      ci.start = body.U64();
      ci.end = body.U64();
      ci.offset = body.U64();
      ci.length = body.U64();
      Cursor m = body.Sub(body.U32());
      while (body.ok && m.ok && m.Left() > 0) {
        const uint16_t ch = m.U16();
        ci.index_offsets[ch] = m.U64();
      }
      ci.index_length = body.U64();
      ci.compression = body.Str();
      ci.compressed = body.U64();
      ci.uncompressed = body.U64();
      if (!body.ok || !m.ok) summary_ok = false;
      chunk_indexes.push_back(std::move(ci));
    } else if (opcode == Opcode::kMetadataIndex) {
      const uint64_t off = body.U64(), length = body.U64();
      body.Str();
      if (!body.ok) summary_ok = false;
      metadata_indexes.emplace_back(off, length);
    } else if (opcode == Opcode::kSummaryOffset) {
      if (summary_offset_start_seen == 0) summary_offset_start_seen = rec;
    }
    pos += 9 + len;
  }
  out.complete = true;
  out.data_crc_ok = data_crc_ok;
  out.summary_statistics = stats;

  // Indexes and statistics against the data.
  bool ok = summary_ok && have_stats;
  ok = ok && stats.message_count == out.messages && stats.chunk_count == chunks.size() &&
       stats.channel_message_counts == counts && stats.channel_count == channels.size() &&
       stats.schema_count == schemas.size() && stats.metadata_count == metadata_seen.size() &&
       metadata_indexes == metadata_seen;
  if (out.messages > 0) ok = ok && stats.message_start_time == first_time && stats.message_end_time == last_time;
  ok = ok && chunk_indexes.size() == chunks.size();
  for (size_t i = 0; ok && i < chunks.size(); ++i) {
    const ChunkSeen& c = chunks[i];
    const ChunkIndexSeen& ci = chunk_indexes[i];
    ok = c.index_ok && c.index_entries == c.messages && ci.offset == c.offset && ci.length == c.length &&
         ci.start == c.start && ci.end == c.end && ci.compressed == c.compressed &&
         ci.uncompressed == c.uncompressed && ci.compression == c.compression &&
         ci.index_offsets == c.index_offsets && ci.index_length == c.index_length;
  }
  for (const auto& [id, s] : schemas) ok = ok && summary_schema_names.count(id) && summary_schema_names[id] == s.name;
  for (const auto& [id, c] : channels) {
    ok = ok && summary_channel_topics.count(id) && summary_channel_topics[id] == c.topic;
  }
  out.indexes_ok = ok;
  if (!out.data_crc_ok) out.error = "DataEnd CRC mismatch (data section damaged)";
  else if (!out.summary_crc_ok) out.error = "summary CRC mismatch (summary damaged)";
  else if (!out.indexes_ok) out.error = "summary, statistics or message indexes disagree with the data";
  return out;
}

MappedFile::MappedFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot open '" + path + "': " + std::strerror(errno));
  struct stat st{};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw std::runtime_error("cannot read '" + path + "': not a regular file");
  }
  size_ = static_cast<size_t>(st.st_size);
  if (size_ > 0) {
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (p == MAP_FAILED) {
      ::close(fd);
      throw std::runtime_error("cannot map '" + path + "': " + std::strerror(errno));
    }
    data_ = static_cast<const uint8_t*>(p);
  }
  ::close(fd);
}

MappedFile::~MappedFile() {
  if (data_ != nullptr) ::munmap(const_cast<uint8_t*>(data_), size_);
}

}  // namespace alma::recorder::mcap
