// Participant with loopback-only transports, endpoint handles and the discovery graph.
#include "participant_impl.hpp"

#include "alma/runtime/endpoint.hpp"
#include "alma/runtime/topic_name.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace alma::runtime {

using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;

TransportConfig DefaultTransportConfig() {
  TransportConfig config;
  if (const char* domain = std::getenv("ALMA_DOMAIN_ID")) {
    char* end = nullptr;
    long value = std::strtol(domain, &end, 10);
    if (end == domain || *end != '\0' || value < 0 || value > 232) {
      throw std::invalid_argument(std::string("ALMA_DOMAIN_ID='") + domain + "': expected an integer in [0, 232]");
    }
    config.domain_id = static_cast<int>(value);
  }
  if (const char* shm = std::getenv("ALMA_DDS_SHM")) config.shared_memory = std::string(shm) != "0";
  if (const char* dir = std::getenv("ALMA_SECURITY_DIR")) config.security.dir = dir;
  if (const char* id = std::getenv("ALMA_SECURITY_IDENTITY")) config.security.identity = id;
  if (const char* ds = std::getenv("ALMA_DISCOVERY_SERVER")) config.discovery_server = ds;
  return config;
}

std::string LocatorToString(const Locator_t& locator) {
  std::ostringstream out;
  switch (locator.kind) {
    case LOCATOR_KIND_UDPv4: out << "UDPv4:" << IPLocator::toIPv4string(locator); break;
    case LOCATOR_KIND_UDPv6: out << "UDPv6:" << IPLocator::toIPv6string(locator); break;
    case LOCATOR_KIND_TCPv4: out << "TCPv4:" << IPLocator::toIPv4string(locator); break;
    case LOCATOR_KIND_SHM: out << "SHM:" << IPLocator::toIPv4string(locator); break;
    default: out << "kind" << locator.kind << ":" << IPLocator::toIPv4string(locator); break;
  }
  out << ":" << locator.port;
  return out.str();
}

dds::DomainParticipantQos MakeParticipantQos(const std::string& name, const TransportConfig& config) {
  dds::DomainParticipantQos qos = dds::PARTICIPANT_QOS_DEFAULT;
  qos.name(name);
  // No builtin transports: they listen and announce on every interface.
  qos.transport().use_builtin_transports = false;
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList = {"127.0.0.1"};
  for (const auto& interface : config.interfaces) udp->interfaceWhiteList.push_back(interface);
  udp->maxInitialPeersRange = config.max_participants_per_host;
  if (config.shared_memory) {
    auto shm = std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>();
    shm->segment_size(config.shm_segment_bytes);
    qos.transport().user_transports.push_back(shm);
  }
  qos.transport().user_transports.push_back(udp);

  // Discovery: unicast only. An explicit metatraffic unicast list stops Fast DDS from adding the default
  // multicast group (239.255.0.1), and the initial peers replace multicast announcements.
  auto& builtin = qos.wire_protocol().builtin;
  builtin.metatrafficMulticastLocatorList.clear();
  builtin.metatrafficUnicastLocatorList.clear();
  builtin.initialPeersList.clear();
  Locator_t loopback;
  loopback.kind = LOCATOR_KIND_UDPv4;
  IPLocator::setIPv4(loopback, "127.0.0.1");
  builtin.metatrafficUnicastLocatorList.push_back(loopback);
  builtin.initialPeersList.push_back(loopback);
  for (const auto& peer : config.peers) {
    Locator_t locator;
    locator.kind = LOCATOR_KIND_UDPv4;
    if (!IPLocator::setIPv4(locator, peer)) {
      throw std::invalid_argument("transport.peers: '" + peer + "' is not an IPv4 address");
    }
    builtin.initialPeersList.push_back(locator);
  }
  if (!config.interfaces.empty()) {
    // Multi-host: also listen for metatraffic on the named interfaces (Fast DDS fills the addresses).
    builtin.metatrafficUnicastLocatorList.clear();
  }
  builtin.avoid_builtin_multicast = true;
  if (!config.discovery_server.empty()) {
    // Client of Fast DDS discovery server(s): discovery goes to the servers only (no peers are probed).
    eprosima::fastdds::rtps::RemoteServerList_t servers;
    if (!eprosima::fastdds::rtps::load_environment_server_info(config.discovery_server, servers)) {
      throw std::invalid_argument("transport.discovery_server: '" + config.discovery_server +
                                  "': expected IPv4:port[;IPv4:port...]");
    }
    builtin.discovery_config.discoveryProtocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT;
    builtin.discovery_config.m_DiscoveryServers = servers;
    builtin.initialPeersList.clear();
  }
  if (config.security.Enabled()) {
    // DDS Security plugins (docs/security.md); throws std::invalid_argument naming a missing file.
    for (const auto& [key, value] : SecurityProperties(config.security)) {
      qos.properties().properties().emplace_back(key, value);
    }
  }
  return qos;
}

bool Participant::WaitForAsyncDeliveries(double timeout_s) {
  std::lock_guard<std::mutex> lock(impl_->writers_mutex);
  const eprosima::fastrtps::Duration_t timeout(timeout_s);
  bool all = true;
  for (dds::DataWriter* w : impl_->async_writers)
    all = w->wait_for_acknowledgments(timeout) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK && all;
  return all;
}

std::vector<std::string> Participant::ConfiguredLocators() const {
  std::vector<std::string> out;
  dds::DomainParticipantQos qos;
  impl_->participant->get_qos(qos);
  const auto& builtin = qos.wire_protocol().builtin;
  for (const auto& l : builtin.metatrafficUnicastLocatorList) out.push_back(LocatorToString(l));
  for (const auto& l : builtin.metatrafficMulticastLocatorList) out.push_back(LocatorToString(l));
  for (const auto& l : qos.wire_protocol().default_unicast_locator_list) out.push_back(LocatorToString(l));
  for (const auto& l : qos.wire_protocol().default_multicast_locator_list) out.push_back(LocatorToString(l));
  return out;
}

Participant::Participant(const std::string& name, const TransportConfig& config)
    : impl_(std::make_unique<detail::ParticipantImpl>()) {
  impl_->name = name;
  impl_->domain_id = config.domain_id;
  auto* factory = dds::DomainParticipantFactory::get_instance();
  impl_->participant = factory->create_participant(static_cast<dds::DomainId_t>(config.domain_id),
                                                   MakeParticipantQos(name, config), &impl_->listener,
                                                   dds::StatusMask::none());
  if (impl_->participant == nullptr) {
    throw std::runtime_error("DDS: could not create participant '" + name + "' in domain " +
                             std::to_string(config.domain_id) +
                             (config.security.Enabled() ? " with security identity '" + config.security.identity +
                                                              "' from '" + config.security.dir +
                                                              "' (invalid certificate, permissions or governance?)"
                                                        : std::string()));
  }
  impl_->publisher = impl_->participant->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  impl_->subscriber = impl_->participant->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (impl_->publisher == nullptr || impl_->subscriber == nullptr) {
    impl_->participant->delete_contained_entities();
    factory->delete_participant(impl_->participant);
    throw std::runtime_error("DDS: could not create publisher/subscriber of participant '" + name + "'");
  }
}

Participant::~Participant() {
  if (impl_->participant != nullptr) {
    impl_->participant->set_listener(nullptr);
    impl_->participant->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(impl_->participant);
  }
}

const std::string& Participant::Name() const { return impl_->name; }
int Participant::DomainId() const { return impl_->domain_id; }

namespace detail {

dds::Topic* ParticipantImpl::AcquireTopic(const std::string& topic_name, const TypeSupport& type) {
  std::lock_guard<std::mutex> lock(mutex);
  auto it = topics.find(topic_name);
  if (it != topics.end()) {
    if (it->second.first->get_type_name() != type.type_name) {
      throw std::invalid_argument("topic '" + topic_name + "' already has type " + it->second.first->get_type_name() +
                                  " in this process, not " + type.type_name);
    }
    ++it->second.second;
    return it->second.first;
  }
  if (participant->find_type(type.type_name).empty()) {
    dds::TypeSupport support(type.create());
    if (support.register_type(participant) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error(std::string("DDS: could not register type ") + type.type_name);
    }
  }
  dds::Topic* topic = participant->create_topic(topic_name, type.type_name, dds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) throw std::runtime_error("DDS: could not create topic '" + topic_name + "'");
  topics.emplace(topic_name, std::make_pair(topic, 1));
  return topic;
}

void ParticipantImpl::ReleaseTopic(dds::Topic* topic) {
  std::lock_guard<std::mutex> lock(mutex);
  auto it = topics.find(topic->get_name());
  if (it == topics.end()) return;
  if (--it->second.second == 0) {
    participant->delete_topic(topic);
    topics.erase(it);
  }
}

namespace {
template <class Guid>
std::string GuidString(const Guid& guid) {
  std::ostringstream out;
  out << guid;
  return out.str();
}
}  // namespace

void GraphListener::on_participant_discovery(dds::DomainParticipant*,
                                             eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) {
  using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
  std::string key = GuidString(info.info.m_guid.guidPrefix);
  std::lock_guard<std::mutex> lock(mutex_);
  if (info.status == Status::REMOVED_PARTICIPANT || info.status == Status::DROPPED_PARTICIPANT) {
    participants_.erase(key);
    for (auto it = endpoints_.begin(); it != endpoints_.end();) {
      it = it->first.rfind(key, 0) == 0 ? endpoints_.erase(it) : std::next(it);
    }
    return;
  }
  ParticipantInfo entry;
  entry.name = info.info.m_participantName.to_string();
  for (const auto& l : info.info.metatraffic_locators.unicast) entry.locators.push_back(LocatorToString(l));
  for (const auto& l : info.info.metatraffic_locators.multicast) entry.locators.push_back(LocatorToString(l));
  for (const auto& l : info.info.default_locators.unicast) entry.locators.push_back(LocatorToString(l));
  for (const auto& l : info.info.default_locators.multicast) entry.locators.push_back(LocatorToString(l));
  participants_[key] = std::move(entry);
}

void GraphListener::on_publisher_discovery(dds::DomainParticipant*,
                                           eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) {
  using Status = eprosima::fastrtps::rtps::WriterDiscoveryInfo;
  std::string key = GuidString(info.info.guid());
  std::lock_guard<std::mutex> lock(mutex_);
  if (info.status == Status::REMOVED_WRITER) {
    endpoints_.erase(key);
  } else {
    endpoints_[key] = {info.info.topicName().to_string(), info.info.typeName().to_string(), true};
  }
}

void GraphListener::on_subscriber_discovery(dds::DomainParticipant*,
                                            eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) {
  using Status = eprosima::fastrtps::rtps::ReaderDiscoveryInfo;
  std::string key = GuidString(info.info.guid());
  std::lock_guard<std::mutex> lock(mutex_);
  if (info.status == Status::REMOVED_READER) {
    endpoints_.erase(key);
  } else {
    endpoints_[key] = {info.info.topicName().to_string(), info.info.typeName().to_string(), false};
  }
}

std::vector<TopicInfo> GraphListener::Topics() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::map<std::string, TopicInfo> by_name;
  for (const auto& [guid, endpoint] : endpoints_) {
    auto& topic = by_name[endpoint.topic];
    topic.name = endpoint.topic;
    if (topic.type.empty()) topic.type = endpoint.type;
    (endpoint.writer ? topic.publishers : topic.subscribers)++;
  }
  std::vector<TopicInfo> out;
  for (auto& [name, topic] : by_name) out.push_back(topic);
  return out;
}

std::vector<ParticipantInfo> GraphListener::Participants() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<ParticipantInfo> out;
  for (const auto& [key, info] : participants_) out.push_back(info);
  return out;
}

// ---- writer -------------------------------------------------------------------------------------------------

struct WriterImpl {
  ParticipantImpl* participant = nullptr;
  dds::Topic* topic = nullptr;
  dds::DataWriter* writer = nullptr;
  std::string topic_name;
};

WriterHandle::WriterHandle(Participant& participant, const std::string& topic, const TypeSupport& type,
                           QosProfile qos)
    : impl_(std::make_unique<WriterImpl>()) {
  impl_->topic_name = ExpandTopicName(topic);
  impl_->participant = &participant.Impl();
  impl_->topic = impl_->participant->AcquireTopic(impl_->topic_name, type);
  const dds::DataWriterQos writer_qos = MakeWriterQos(qos);
  impl_->writer = impl_->participant->publisher->create_datawriter(impl_->topic, writer_qos);
  if (impl_->writer == nullptr) {
    impl_->participant->ReleaseTopic(impl_->topic);
    throw std::runtime_error("DDS: could not create a writer on '" + impl_->topic_name + "'");
  }
  if (writer_qos.publish_mode().kind == dds::ASYNCHRONOUS_PUBLISH_MODE) {
    std::lock_guard<std::mutex> lock(impl_->participant->writers_mutex);
    impl_->participant->async_writers.push_back(impl_->writer);
  }
}

WriterHandle::~WriterHandle() {
  {
    std::lock_guard<std::mutex> lock(impl_->participant->writers_mutex);
    auto& w = impl_->participant->async_writers;
    w.erase(std::remove(w.begin(), w.end(), impl_->writer), w.end());
  }
  impl_->participant->publisher->delete_datawriter(impl_->writer);
  impl_->participant->ReleaseTopic(impl_->topic);
}

bool WriterHandle::Write(const void* sample) {
  // DataWriter::write takes a non-const pointer but does not modify the sample.
  return impl_->writer->write(const_cast<void*>(sample));
}

size_t WriterHandle::MatchedReaders() const {
  // get_matched_subscriptions() is not implemented in Fast DDS 2.9; the matched status is.
  dds::PublicationMatchedStatus status;
  impl_->writer->get_publication_matched_status(status);
  return static_cast<size_t>(std::max(0, status.current_count));
}

const std::string& WriterHandle::Topic() const { return impl_->topic_name; }

// ---- reader -------------------------------------------------------------------------------------------------

struct ReaderImpl : public dds::DataReaderListener {
  ParticipantImpl* participant = nullptr;
  dds::Topic* topic = nullptr;
  dds::DataReader* reader = nullptr;
  std::string topic_name;
  eprosima::fastdds::dds::TopicDataType* type = nullptr;
  void* buffer = nullptr;
  SampleSink sink = nullptr;
  void* context = nullptr;
  std::atomic<bool> closing{false};
  std::atomic<int> inside{0};

  void on_data_available(dds::DataReader* r) override {
    inside.fetch_add(1, std::memory_order_acq_rel);
    if (!closing.load(std::memory_order_acquire)) {
      dds::SampleInfo info;
      while (r->take_next_sample(buffer, &info) == ReturnCode_t::RETCODE_OK) {
        if (info.valid_data) sink(context, buffer);
      }
    }
    inside.fetch_sub(1, std::memory_order_acq_rel);
  }
};

ReaderHandle::ReaderHandle(Participant& participant, const std::string& topic, const TypeSupport& type,
                           QosProfile qos, SampleSink sink, void* context)
    : impl_(std::make_unique<ReaderImpl>()) {
  impl_->topic_name = ExpandTopicName(topic);
  impl_->participant = &participant.Impl();
  impl_->sink = sink;
  impl_->context = context;
  impl_->type = type.create();
  impl_->buffer = impl_->type->createData();
  impl_->topic = impl_->participant->AcquireTopic(impl_->topic_name, type);
  impl_->reader = impl_->participant->subscriber->create_datareader(impl_->topic, MakeReaderQos(qos), impl_.get(),
                                                                    dds::StatusMask::data_available());
  if (impl_->reader == nullptr) {
    impl_->participant->ReleaseTopic(impl_->topic);
    impl_->type->deleteData(impl_->buffer);
    delete impl_->type;
    throw std::runtime_error("DDS: could not create a reader on '" + impl_->topic_name + "'");
  }
}

ReaderHandle::~ReaderHandle() {
  impl_->closing.store(true, std::memory_order_release);
  impl_->reader->set_listener(nullptr);
  while (impl_->inside.load(std::memory_order_acquire) != 0) std::this_thread::yield();
  impl_->participant->subscriber->delete_datareader(impl_->reader);
  impl_->participant->ReleaseTopic(impl_->topic);
  impl_->type->deleteData(impl_->buffer);
  delete impl_->type;
}

size_t ReaderHandle::MatchedWriters() const {
  dds::SubscriptionMatchedStatus status;
  impl_->reader->get_subscription_matched_status(status);
  return static_cast<size_t>(std::max(0, status.current_count));
}

const std::string& ReaderHandle::Topic() const { return impl_->topic_name; }

}  // namespace detail

std::vector<TopicInfo> DiscoveredTopics(Participant& participant) { return participant.Impl().listener.Topics(); }

std::vector<ParticipantInfo> DiscoveredParticipantInfo(Participant& participant) {
  return participant.Impl().listener.Participants();
}

}  // namespace alma::runtime
