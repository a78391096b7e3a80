// Player: republishes an MCAP file's CDR messages with raw writers of the recorded type names and QoS.
#include "alma/recorder/dds.hpp"

#include "alma/runtime/introspection.hpp"
#include "alma/runtime/messages.hpp"
#include "participant_impl.hpp"
#include "qos_metadata.hpp"
#include "raw_type.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <time.h>

#include <algorithm>
#include <set>
#include <stdexcept>
#include <thread>

namespace alma::recorder {

namespace dds = eprosima::fastdds::dds;

namespace {

struct Stored {
  uint16_t channel;
  uint64_t log_time;
  size_t offset, size;
};

void SleepUntil(uint64_t steady_ns) {
  timespec ts{static_cast<time_t>(steady_ns / 1000000000ull), static_cast<long>(steady_ns % 1000000000ull)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace

PlayResult Play(const PlayOptions& options, const std::atomic<bool>* stop) {
  if (!(options.rate > 0.0) || options.rate > 1000.0) throw std::invalid_argument("bag play: --rate must be in (0, 1000]");
  // Read everything first: playback must not stall on decompression.
  std::map<uint16_t, mcap::Schema> schemas;
  std::map<uint16_t, mcap::Channel> channels;
  std::vector<Stored> messages;
  std::vector<uint8_t> arena;
  mcap::ScanResult scan;
  {
    mcap::MappedFile file(options.path);
    mcap::Visitor v;
    v.schema = [&](const mcap::Schema& s) { schemas[s.id] = s; };
    v.channel = [&](const mcap::Channel& c) { channels[c.id] = c; };
    v.message = [&](const mcap::Message& m) {
      messages.push_back({m.channel_id, m.log_time, arena.size(), m.size});
      arena.insert(arena.end(), m.data, m.data + m.size);
    };
    scan = mcap::Scan(file.Data(), file.Size(), v);
  }
  if (!scan.header_ok) throw std::runtime_error("bag play: '" + options.path + "': " + scan.error);
  std::set<std::string> wanted(options.topics.begin(), options.topics.end());
  for (const auto& t : wanted) {
    bool found = false;
    for (const auto& [id, c] : channels) found = found || c.topic == t;
    if (!found) throw std::runtime_error("bag play: topic '" + t + "' is not in '" + options.path + "'");
  }
  std::stable_sort(messages.begin(), messages.end(),
                   [](const Stored& a, const Stored& b) { return a.log_time < b.log_time; });

  auto* factory = dds::DomainParticipantFactory::get_instance();
  const runtime::TransportConfig transport = runtime::DefaultTransportConfig();
  dds::DomainParticipant* participant = factory->create_participant(
      static_cast<dds::DomainId_t>(transport.domain_id), runtime::MakeParticipantQos(options.participant_name, transport));
  if (participant == nullptr) throw std::runtime_error("DDS: could not create the player's participant");
  struct Cleanup {
    dds::DomainParticipant* p;
    ~Cleanup() {
      p->delete_contained_entities();
      dds::DomainParticipantFactory::get_instance()->delete_participant(p);
    }
  } cleanup{participant};
  dds::Publisher* publisher = participant->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  if (publisher == nullptr) throw std::runtime_error("DDS: could not create the player's publisher");

  std::map<uint16_t, dds::DataWriter*> writers;
  for (const auto& [id, c] : channels) {
    if (!wanted.empty() && wanted.count(c.topic) == 0) continue;
    if (c.message_encoding != "cdr") {
      throw std::runtime_error("bag play: channel '" + c.topic + "' has message encoding '" + c.message_encoding +
                               "', only cdr can be republished");
    }
    std::string type;
    if (auto it = c.metadata.find("type_name"); it != c.metadata.end()) type = it->second;
    if (type.empty() && schemas.count(c.schema_id)) type = schemas[c.schema_id].name;
    if (type.empty()) throw std::runtime_error("bag play: channel '" + c.topic + "' has no type name");
    if (participant->find_type(type).empty()) {
      uint32_t max_size = 16u << 20;
      if (const auto* info = runtime::FindMessage(type); info != nullptr && type.rfind("alma::msg::", 0) == 0) {
        std::unique_ptr<dds::TopicDataType> t(info->support->create());
        max_size = std::max<uint32_t>(t->m_typeSize, 64);
      }
      dds::TypeSupport support(new detail::RawType(type, max_size));
      if (support.register_type(participant) != ReturnCode_t::RETCODE_OK) {
        throw std::runtime_error("bag play: cannot register type '" + type + "'");
      }
    }
    dds::Topic* topic = participant->create_topic(c.topic, type, dds::TOPIC_QOS_DEFAULT);
    if (topic == nullptr) throw std::runtime_error("bag play: cannot create topic '" + c.topic + "' (" + type + ")");
    dds::DataWriter* w = publisher->create_datawriter(topic, detail::PlayerWriterQos(c.metadata));
    if (w == nullptr) throw std::runtime_error("bag play: cannot create a writer on '" + c.topic + "'");
    writers[id] = w;
  }
  PlayResult result;
  result.writers = writers.size();
  if (writers.empty() || messages.empty()) return result;

  // Discovery: wait until every writer matched a reader (or the wait ends).
  const auto wait_end = std::chrono::steady_clock::now() + std::chrono::duration<double>(options.wait_for_subscribers_s);
  while (std::chrono::steady_clock::now() < wait_end) {
    bool all = true;
    for (const auto& [id, w] : writers) {
      dds::PublicationMatchedStatus status;
      w->get_publication_matched_status(status);
      all = all && status.current_count > 0;
    }
    if (all || (stop != nullptr && stop->load())) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // A writer matches a reader before that reader has matched the writer (discovery is not symmetric in
  // time); samples sent in between are dropped by the reader. Give the readers' side a moment.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));

  detail::RawSample sample;
  do {
    const uint64_t t0 = runtime::SteadyNowNs();
    const uint64_t first = messages.front().log_time;
    for (const Stored& m : messages) {
      if (stop != nullptr && stop->load()) return result;
      auto it = writers.find(m.channel);
      if (it == writers.end()) continue;
      SleepUntil(t0 + static_cast<uint64_t>(static_cast<double>(m.log_time - first) / options.rate));
      sample.assign(arena.begin() + static_cast<std::ptrdiff_t>(m.offset),
                    arena.begin() + static_cast<std::ptrdiff_t>(m.offset + m.size));
      if (it->second->write(&sample)) {
        ++result.published;
      } else {
        ++result.refused;
      }
    }
  } while (options.loop && (stop == nullptr || !stop->load()));
  // Let reliable writers deliver before the participant goes.
  for (const auto& [id, w] : writers) w->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(1, 0));
  return result;
}

bool DecodeToJson(const std::string& type_name, const uint8_t* data, size_t size, std::string& json,
                  std::string& error) {
  const runtime::MessageInfo* info = runtime::FindMessage(type_name);
  if (info == nullptr || type_name.rfind("alma::msg::", 0) != 0) {
    error = "no decoder for type '" + type_name + "' (only alma::msg types)";
    return false;
  }
  std::unique_ptr<dds::TopicDataType> type(info->support->create());
  if (size > type->m_typeSize + 64 || size < 4) {
    error = "payload of " + std::to_string(size) + " bytes does not fit " + type_name;
    return false;
  }
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(size));
  std::memcpy(payload.data, data, size);
  payload.length = static_cast<uint32_t>(size);
  void* sample = type->createData();
  bool ok = false;
  try {
    ok = type->deserialize(&payload, sample);
  } catch (const std::exception& e) {
    error = std::string("CDR decode failed: ") + e.what();
  }
  if (ok) json = info->to_json(sample, -1);
  else if (error.empty()) error = "CDR decode of " + type_name + " failed";
  type->deleteData(sample);
  return ok;
}

}  // namespace alma::recorder
