#include "qos_metadata.hpp"

#include <sstream>

namespace alma::recorder::detail {

namespace {
std::string DurationNs(const eprosima::fastrtps::Duration_t& d) {
  if (d == eprosima::fastrtps::c_TimeInfinite) return "infinite";
  return std::to_string(static_cast<int64_t>(d.seconds) * 1000000000ll + static_cast<int64_t>(d.nanosec));
}
}  // namespace

std::map<std::string, std::string> WriterQosMetadata(const eprosima::fastrtps::rtps::WriterProxyData& writer) {
  const auto& q = writer.m_qos;
  std::map<std::string, std::string> m;
  m["type_name"] = writer.typeName().to_string();
  m["reliability"] = q.m_reliability.kind == dds::RELIABLE_RELIABILITY_QOS ? "reliable" : "best_effort";
  switch (q.m_durability.kind) {
    case dds::VOLATILE_DURABILITY_QOS: m["durability"] = "volatile"; break;
    case dds::TRANSIENT_LOCAL_DURABILITY_QOS: m["durability"] = "transient_local"; break;
    case dds::TRANSIENT_DURABILITY_QOS: m["durability"] = "transient"; break;
    case dds::PERSISTENT_DURABILITY_QOS: m["durability"] = "persistent"; break;
  }
  m["ownership"] = q.m_ownership.kind == dds::EXCLUSIVE_OWNERSHIP_QOS ? "exclusive" : "shared";
  switch (q.m_liveliness.kind) {
    case dds::AUTOMATIC_LIVELINESS_QOS: m["liveliness"] = "automatic"; break;
    case dds::MANUAL_BY_PARTICIPANT_LIVELINESS_QOS: m["liveliness"] = "manual_by_participant"; break;
    case dds::MANUAL_BY_TOPIC_LIVELINESS_QOS: m["liveliness"] = "manual_by_topic"; break;
  }
  m["deadline_ns"] = DurationNs(q.m_deadline.period);
  m["lifespan_ns"] = DurationNs(q.m_lifespan.duration);
  std::ostringstream partitions;
  bool first = true;
  for (auto it = q.m_partition.begin(); it != q.m_partition.end(); ++it) {
    partitions << (first ? "" : ",") << it->name();
    first = false;
  }
  m["partition"] = partitions.str();
  return m;
}

dds::DataReaderQos RecorderReaderQos(bool reliable, bool transient_local) {
  dds::DataReaderQos qos = dds::DATAREADER_QOS_DEFAULT;
  qos.reliability().kind = reliable ? dds::RELIABLE_RELIABILITY_QOS : dds::BEST_EFFORT_RELIABILITY_QOS;
  qos.durability().kind = transient_local ? dds::TRANSIENT_LOCAL_DURABILITY_QOS : dds::VOLATILE_DURABILITY_QOS;
  // Keep all: the listener takes every sample at once; the limits only bound a stalled process.
  qos.history().kind = dds::KEEP_ALL_HISTORY_QOS;
  qos.resource_limits().max_samples = 20000;
  qos.resource_limits().max_instances = 1;
  qos.resource_limits().max_samples_per_instance = 20000;
  qos.resource_limits().allocated_samples = 256;
  qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
  qos.data_sharing().off();
  return qos;
}

dds::DataWriterQos PlayerWriterQos(const std::map<std::string, std::string>& metadata) {
  auto get = [&](const char* key) {
    auto it = metadata.find(key);
    return it == metadata.end() ? std::string() : it->second;
  };
  dds::DataWriterQos qos = dds::DATAWRITER_QOS_DEFAULT;
  const bool reliable = get("reliability") == "reliable";
  const bool transient_local = get("durability") == "transient_local";
  qos.reliability().kind = reliable ? dds::RELIABLE_RELIABILITY_QOS : dds::BEST_EFFORT_RELIABILITY_QOS;
  qos.reliability().max_blocking_time = eprosima::fastrtps::Duration_t(0, 0);
  qos.durability().kind = transient_local ? dds::TRANSIENT_LOCAL_DURABILITY_QOS : dds::VOLATILE_DURABILITY_QOS;
  qos.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = 10;
  qos.resource_limits().max_samples = 10;
  qos.resource_limits().max_instances = 1;
  qos.resource_limits().max_samples_per_instance = 10;
  qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
  qos.data_sharing().off();
  return qos;
}

}  // namespace alma::recorder::detail
