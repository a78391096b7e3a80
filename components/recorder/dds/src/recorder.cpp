// Recorder: discovery-driven raw CDR readers feeding an MCAP writer thread (see dds.hpp).
#include "alma/recorder/dds.hpp"
#include "alma/recorder/idl_schemas.hpp"

#include "alma/runtime/introspection.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/topic_name.hpp"
#include "participant_impl.hpp"  // runtime-private: the project's participant QoS (transport defaults)
#include "qos_metadata.hpp"
#include "raw_type.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <set>
#include <thread>

namespace alma::recorder {

namespace dds = eprosima::fastdds::dds;
using detail::ArenaSample;

namespace {
uint32_t MaxSizeOf(const std::string& type) {
  if (const auto* info = runtime::FindMessage(type); info != nullptr && type.rfind("alma::msg::", 0) == 0) {
    std::unique_ptr<dds::TopicDataType> t(info->support->create());
    return std::max<uint32_t>(t->m_typeSize, 64);
  }
  return 16u << 20;
}
}  // namespace

struct Recorder::Impl : public dds::DomainParticipantListener {
  struct Discovered {
    std::string topic, type;
    bool reliable, transient_local;
    std::map<std::string, std::string> metadata;
  };
  struct Topic;
  struct ReaderListener : public dds::DataReaderListener {
    Impl* impl = nullptr;
    Topic* topic = nullptr;
    void on_data_available(dds::DataReader* reader) override { impl->OnData(*topic, reader); }
    // Samples DDS reports as lost before this reader got them (writer-side drops, GAPs): for diagnosis.
    void on_sample_lost(dds::DataReader*, const dds::SampleLostStatus& status) override {
      topic->lost.store(static_cast<uint64_t>(status.total_count), std::memory_order_relaxed);
    }
    void on_sample_rejected(dds::DataReader*, const dds::SampleRejectedStatus& status) override {
      topic->rejected.store(static_cast<uint64_t>(status.total_count), std::memory_order_relaxed);
    }
  };
  struct Topic {
    size_t index = 0;
    std::string name, type;
    std::map<std::string, std::string> metadata;
    dds::Topic* dds_topic = nullptr;
    dds::DataReader* reader = nullptr;
    ReaderListener listener;
    std::atomic<uint64_t> received{0}, lost{0}, rejected{0};
    int channel = -1;  // writer thread only
  };
  struct Pending {  // one taken sample; its payload is [offset, offset + size) of the batch's byte arena
    uint32_t topic = 0;
    uint32_t sequence = 0;
    uint64_t log_time = 0, publish_time = 0;
    size_t offset = 0, size = 0;
  };

  RecorderOptions options;
  mcap::Writer writer;
  std::set<std::string> wanted;
  dds::DomainParticipant* participant = nullptr;
  dds::Subscriber* subscriber = nullptr;
  eprosima::fastrtps::rtps::GuidPrefix_t own_prefix;

  mutable std::mutex topics_mutex;
  std::vector<std::unique_ptr<Topic>> topics;
  std::map<std::string, size_t> topic_by_name;

  std::mutex discovery_mutex;
  std::condition_variable discovery_cv;
  std::vector<Discovered> discovered;
  std::thread discovery_thread;

  // Hand-over to the writer thread: the DDS callbacks append to `in` + `in_bytes`, the writer thread swaps them
  // with `out` + `out_bytes` every 5 ms. Cleared, not freed: no allocation once they reached the largest batch.
  std::mutex queue_mutex;
  std::condition_variable queue_cv;
  std::vector<Pending> in, out;
  std::vector<uint8_t> in_bytes, out_bytes;
  std::vector<size_t> new_topics_in, new_topics_out;
  std::thread writer_thread;

  std::atomic<bool> stopping{false}, closing{false};
  std::atomic<int> inside{0};
  std::atomic<uint64_t> written{0};
  mutable std::mutex error_mutex;
  std::string error;
  bool stopped = false;

  void on_publisher_discovery(dds::DomainParticipant*, eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::WriterDiscoveryInfo;
    if (info.status != Status::DISCOVERED_WRITER) return;
    if (info.info.guid().guidPrefix == own_prefix) return;
    Discovered d;
    d.topic = info.info.topicName().to_string();
    d.type = info.info.typeName().to_string();
    d.reliable = info.info.m_qos.m_reliability.kind == dds::RELIABLE_RELIABILITY_QOS;
    d.transient_local = info.info.m_qos.m_durability.kind == dds::TRANSIENT_LOCAL_DURABILITY_QOS;
    d.metadata = detail::WriterQosMetadata(info.info);
    {
      std::lock_guard<std::mutex> lock(discovery_mutex);
      discovered.push_back(std::move(d));
    }
    discovery_cv.notify_one();
  }

  void OnData(Topic& topic, dds::DataReader* reader) {
    inside.fetch_add(1, std::memory_order_acq_rel);
    if (!closing.load(std::memory_order_acquire)) {
      // Everything the reader holds, in one go: each take appends the payload to the batch's arena.
      std::lock_guard<std::mutex> lock(queue_mutex);
      ArenaSample sample;
      sample.arena = &in_bytes;
      dds::SampleInfo info;
      uint64_t taken = 0;
      while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;  // no payload (dispose/unregister): nothing appended
        Pending p;
        p.topic = static_cast<uint32_t>(topic.index);
        p.sequence = static_cast<uint32_t>(info.sample_identity.sequence_number().to64long());
        const int64_t rx = info.reception_timestamp.to_ns();
        p.log_time = rx > 0 ? static_cast<uint64_t>(rx) : runtime::WallNowNs();
        const int64_t src = info.source_timestamp.to_ns();
        p.publish_time = src > 0 ? static_cast<uint64_t>(src) : p.log_time;
        p.offset = sample.offset;
        p.size = sample.size;
        in.push_back(p);
        ++taken;
      }
      topic.received.fetch_add(taken, std::memory_order_relaxed);
    }
    inside.fetch_sub(1, std::memory_order_acq_rel);
  }

  void Subscribe(const Discovered& d) {
    if (!options.all && wanted.count(d.topic) == 0) return;
    {
      std::lock_guard<std::mutex> lock(topics_mutex);
      if (topic_by_name.count(d.topic)) return;  // first writer decides the reader's QoS
    }
    if (participant->find_type(d.type).empty()) {
      dds::TypeSupport support(new detail::ArenaRawType(d.type, MaxSizeOf(d.type)));
      if (support.register_type(participant) != ReturnCode_t::RETCODE_OK) {
        SetError("cannot register type '" + d.type + "' for topic '" + d.topic + "'");
        return;
      }
    }
    auto t = std::make_unique<Topic>();
    t->name = d.topic;
    t->type = d.type;
    t->metadata = d.metadata;
    t->listener.impl = this;
    t->listener.topic = t.get();
    t->dds_topic = participant->create_topic(d.topic, d.type, dds::TOPIC_QOS_DEFAULT);
    if (t->dds_topic == nullptr) {
      SetError("cannot create topic '" + d.topic + "' with type '" + d.type + "'");
      return;
    }
    Topic* raw = t.get();
    {
      std::lock_guard<std::mutex> lock(topics_mutex);
      raw->index = topics.size();
      topic_by_name[d.topic] = raw->index;
      topics.push_back(std::move(t));
    }
    {
      std::lock_guard<std::mutex> lock(queue_mutex);  // the channel is written before any of its messages
      new_topics_in.push_back(raw->index);
    }
    raw->reader = subscriber->create_datareader(raw->dds_topic, detail::RecorderReaderQos(d.reliable, d.transient_local),
                                                &raw->listener,
                                                dds::StatusMask::data_available() << dds::StatusMask::sample_lost()
                                                                                  << dds::StatusMask::sample_rejected());
    if (raw->reader == nullptr) SetError("cannot create a reader on '" + d.topic + "'");
  }

  void DiscoveryLoop() {
    std::unique_lock<std::mutex> lock(discovery_mutex);
    while (!stopping.load()) {
      discovery_cv.wait_for(lock, std::chrono::milliseconds(50));
      std::vector<Discovered> batch;
      batch.swap(discovered);
      lock.unlock();
      for (const auto& d : batch) {
        if (!stopping.load()) Subscribe(d);
      }
      lock.lock();
    }
  }

  void SetError(const std::string& e) {
    std::lock_guard<std::mutex> lock(error_mutex);
    if (error.empty()) error = e;
  }
  bool Failed() const {
    std::lock_guard<std::mutex> lock(error_mutex);
    return !error.empty();
  }

  void AddChannel(Topic& t, std::map<std::string, uint16_t>& schemas) {
    uint16_t schema = 0;
    auto it = schemas.find(t.type);
    if (it != schemas.end()) {
      schema = it->second;
    } else {
      const std::string idl = FlattenedIdl(t.type);
      if (!idl.empty()) schema = writer.AddSchema(t.type, "omgidl", idl);
      schemas[t.type] = schema;
    }
    t.channel = writer.AddChannel(schema, t.name, "cdr", t.metadata);
  }

  void WriterLoop() {
    using Clock = std::chrono::steady_clock;
    const auto interval = std::chrono::duration<double>(options.flush_interval_s);
    auto last_flush = Clock::now();
    std::map<std::string, uint16_t> schemas;
    std::vector<int> channels;  // per topic index (writer thread only)
    while (true) {
      bool stop = false;
      {
        std::unique_lock<std::mutex> lock(queue_mutex);
        queue_cv.wait_for(lock, std::chrono::milliseconds(5), [&] { return stopping.load(); });
        stop = stopping.load();
        in.swap(out);
        in_bytes.swap(out_bytes);
        in.clear();  // the previous batch, written already
        in_bytes.clear();
        new_topics_in.swap(new_topics_out);
      }
      if (!Failed()) {
        try {
          for (size_t index : new_topics_out) {
            Topic* t;
            {
              std::lock_guard<std::mutex> lock(topics_mutex);
              t = topics[index].get();
            }
            AddChannel(*t, schemas);
            if (channels.size() <= index) channels.resize(index + 1, -1);
            channels[index] = t->channel;
          }
          for (const Pending& p : out) {
            mcap::Message m;
            m.channel_id = static_cast<uint16_t>(channels[p.topic]);
            m.sequence = p.sequence;
            m.log_time = p.log_time;
            m.publish_time = p.publish_time;
            m.data = out_bytes.data() + p.offset;
            m.size = p.size;
            writer.Write(m);
            written.fetch_add(1, std::memory_order_relaxed);
          }
          if (Clock::now() - last_flush >= interval) {
            writer.Flush();
            last_flush = Clock::now();
          }
        } catch (const std::exception& e) {
          SetError(e.what());
        }
      }
      new_topics_out.clear();
      if (stop) {
        std::lock_guard<std::mutex> lock(queue_mutex);
        if (in.empty() && new_topics_in.empty()) break;
      }
    }
  }
};

Recorder::Recorder(const RecorderOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.options = options;
  if (!options.all && options.topics.empty()) throw std::invalid_argument("bag record: name topics or use --all");
  for (const auto& t : options.topics) d.wanted.insert(runtime::ExpandTopicName(t));
  if (!(options.flush_interval_s > 0.0) || options.flush_interval_s > 60.0) {
    throw std::invalid_argument("bag record: flush interval must be in (0, 60] s");
  }
  d.writer.Open(options.path, options.writer);  // throws naming the path
  auto* factory = dds::DomainParticipantFactory::get_instance();
  const runtime::TransportConfig transport = runtime::DefaultTransportConfig();
  dds::DomainParticipantQos qos = runtime::MakeParticipantQos(options.participant_name, transport);
  // Deeper receive queues than a component's: bursts (a descheduled receive thread, a large MpcPlan) must not
  // overflow the recorder's shared-memory port or UDP socket.
  for (auto& t : qos.transport().user_transports) {
    if (auto shm = std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(t)) {
      shm->port_queue_capacity(8192);
    } else if (auto udp = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(t)) {
      udp->receiveBufferSize = 8u << 20;
    }
  }
  d.participant = factory->create_participant(static_cast<dds::DomainId_t>(transport.domain_id), qos, &d,
                                              dds::StatusMask::none());
  if (d.participant == nullptr) throw std::runtime_error("DDS: could not create the recorder's participant");
  d.own_prefix = d.participant->guid().guidPrefix;
  d.subscriber = d.participant->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (d.subscriber == nullptr) {
    d.participant->set_listener(nullptr);
    d.participant->delete_contained_entities();
    factory->delete_participant(d.participant);
    throw std::runtime_error("DDS: could not create the recorder's subscriber");
  }
  d.writer_thread = std::thread([&d] { d.WriterLoop(); });
  d.discovery_thread = std::thread([&d] { d.DiscoveryLoop(); });
}

Recorder::~Recorder() {
  try {
    Stop();
  } catch (...) {
  }
}

void Recorder::Stop() {
  Impl& d = *impl_;
  if (d.stopped) return;
  d.stopped = true;
  // Discovery first (no new readers), then the readers (no new samples), then drain and close the file.
  d.participant->set_listener(nullptr);
  {
    std::lock_guard<std::mutex> lock(d.discovery_mutex);
    d.stopping.store(true);
  }
  d.discovery_cv.notify_all();
  d.discovery_thread.join();
  {
    std::lock_guard<std::mutex> lock(d.topics_mutex);
    for (auto& t : d.topics) {
      if (t->reader != nullptr) t->reader->set_listener(nullptr);
    }
  }
  d.closing.store(true, std::memory_order_release);
  while (d.inside.load(std::memory_order_acquire) != 0) std::this_thread::yield();
  d.queue_cv.notify_all();
  d.writer_thread.join();
  d.participant->delete_contained_entities();
  dds::DomainParticipantFactory::get_instance()->delete_participant(d.participant);
  d.participant = nullptr;
  if (d.Failed()) {
    try {
      d.writer.Close();  // keep what was written readable
    } catch (...) {
    }
    throw std::runtime_error("bag record: " + Error());
  }
  // What DDS reported per topic, for `alma bag info` (a Metadata record named "alma_recorder").
  mcap::Metadata md;
  md.name = "alma_recorder";
  for (const auto& t : Stats()) {
    md.metadata["received:" + t.topic] = std::to_string(t.received);
    md.metadata["lost_upstream:" + t.topic] = std::to_string(t.lost);
    md.metadata["rejected:" + t.topic] = std::to_string(t.rejected);
  }
  d.writer.AddMetadata(md);
  d.writer.Close();
}

std::vector<TopicStats> Recorder::Stats() const {
  std::lock_guard<std::mutex> lock(impl_->topics_mutex);
  std::vector<TopicStats> out;
  for (const auto& t : impl_->topics) {
    out.push_back({t->name, t->type, t->received.load(), t->lost.load(), t->rejected.load()});
  }
  return out;
}

uint64_t Recorder::Written() const { return impl_->written.load(); }

std::vector<std::string> Recorder::MissingTopics() const {
  std::lock_guard<std::mutex> lock(impl_->topics_mutex);
  std::vector<std::string> out;
  for (const auto& w : impl_->wanted) {
    if (impl_->topic_by_name.count(w) == 0) out.push_back(w);
  }
  return out;
}

std::string Recorder::Error() const {
  std::lock_guard<std::mutex> lock(impl_->error_mutex);
  return impl_->error;
}

}  // namespace alma::recorder
