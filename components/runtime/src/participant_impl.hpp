#pragma once
// Private: the Fast DDS objects behind Participant (only runtime sources include this).
#include "alma/runtime/graph.hpp"
#include "alma/runtime/message_traits.hpp"
#include "alma/runtime/participant.hpp"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>

#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace alma::runtime {

namespace dds = eprosima::fastdds::dds;

/// The project's participant QoS for a transport config (GUIDE section 5).
dds::DomainParticipantQos MakeParticipantQos(const std::string& name, const TransportConfig& config);
/// Writer/reader QoS of a named profile.
dds::DataWriterQos MakeWriterQos(QosProfile profile);
dds::DataReaderQos MakeReaderQos(QosProfile profile);
std::string LocatorToString(const eprosima::fastrtps::rtps::Locator_t& locator);

namespace detail {

class GraphListener : public dds::DomainParticipantListener {
 public:
  void on_participant_discovery(dds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
  void on_publisher_discovery(dds::DomainParticipant*, eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;
  void on_subscriber_discovery(dds::DomainParticipant*, eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override;

  std::vector<TopicInfo> Topics() const;
  std::vector<ParticipantInfo> Participants() const;

 private:
  struct Endpoint {
    std::string topic, type;
    bool writer;
  };
  mutable std::mutex mutex_;
  std::map<std::string, Endpoint> endpoints_;             // by GUID string
  std::map<std::string, ParticipantInfo> participants_;   // by GUID prefix string
};

struct ParticipantImpl {
  std::string name;
  int domain_id = 0;
  GraphListener listener;
  dds::DomainParticipant* participant = nullptr;
  dds::Publisher* publisher = nullptr;
  dds::Subscriber* subscriber = nullptr;

  /// Topic of `name` with `type` (registered on first use); reference counted; throws on a type clash.
  dds::Topic* AcquireTopic(const std::string& name, const TypeSupport& type);
  void ReleaseTopic(dds::Topic* topic);

  std::mutex mutex;
  std::map<std::string, std::pair<dds::Topic*, int>> topics;
  std::mutex writers_mutex;
  std::vector<dds::DataWriter*> async_writers;  ///< asynchronous-publish writers (WaitForAsyncDeliveries)
};

}  // namespace detail
}  // namespace alma::runtime
