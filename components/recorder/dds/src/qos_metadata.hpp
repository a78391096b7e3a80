#pragma once
// Private: the writer QoS a recorder saw in discovery, as MCAP channel metadata, and back (for play).
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>

#include <map>
#include <string>

namespace alma::recorder::detail {

namespace dds = eprosima::fastdds::dds;

/// "reliability", "durability", "ownership", "liveliness", "deadline_ns", "lifespan_ns", "partition",
/// "type_name" (the DDS type name) from the discovered writer.
std::map<std::string, std::string> WriterQosMetadata(const eprosima::fastrtps::rtps::WriterProxyData& writer);
/// Recorder-side reader QoS for a discovered writer: same reliability and durability, keep-all history.
dds::DataReaderQos RecorderReaderQos(bool reliable, bool transient_local);
/// Writer QoS for republishing a channel recorded with `metadata` (reliability and durability kept; never blocks).
dds::DataWriterQos PlayerWriterQos(const std::map<std::string, std::string>& metadata);

}  // namespace alma::recorder::detail
