#include "alma/recorder/bag_info.hpp"

#include <cstdlib>

namespace alma::recorder {

BagSummary Summarize(const std::string& path) {
  BagSummary out;
  out.path = path;
  mcap::MappedFile file(path);
  out.file_bytes = file.Size();
  std::map<uint16_t, mcap::Schema> schemas;
  std::map<uint16_t, size_t> index;
  std::vector<uint32_t> last_seq;
  mcap::Visitor v;
  v.schema = [&](const mcap::Schema& s) { schemas[s.id] = s; };
  v.channel = [&](const mcap::Channel& c) {
    TopicSummary t;
    t.topic = c.topic;
    t.message_encoding = c.message_encoding;
    t.metadata = c.metadata;
    if (auto it = schemas.find(c.schema_id); it != schemas.end()) {
      t.type = it->second.name;
      t.schema_encoding = it->second.encoding;
    } else if (auto m = c.metadata.find("type_name"); m != c.metadata.end()) {
      t.type = m->second;
    }
    index[c.id] = out.topics.size();
    out.topics.push_back(std::move(t));
    last_seq.push_back(0);
  };
  v.message = [&](const mcap::Message& m) {
    const size_t i = index.at(m.channel_id);
    TopicSummary& t = out.topics[i];
    if (t.count == 0) {
      t.first_ns = t.last_ns = m.log_time;
    } else {
      t.first_ns = std::min(t.first_ns, m.log_time);
      t.last_ns = std::max(t.last_ns, m.log_time);
      if (m.sequence > last_seq[i] + 1) t.sequence_gaps += m.sequence - last_seq[i] - 1;
    }
    last_seq[i] = m.sequence;
    ++t.count;
    t.bytes += m.size;
    if (out.start_ns == 0 || m.log_time < out.start_ns) out.start_ns = m.log_time;
    out.end_ns = std::max(out.end_ns, m.log_time);
  };
  std::map<std::string, std::string> recorder_stats;
  v.metadata = [&](const mcap::Metadata& md) {
    if (md.name == "alma_recorder") recorder_stats = md.metadata;
  };
  out.scan = mcap::Scan(file.Data(), file.Size(), v);
  for (auto& t : out.topics) {
    auto it = recorder_stats.find("lost_upstream:" + t.topic);
    if (it != recorder_stats.end()) t.upstream_lost = std::strtoll(it->second.c_str(), nullptr, 10);
  }
  return out;
}

}  // namespace alma::recorder
