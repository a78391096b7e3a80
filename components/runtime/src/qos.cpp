// Named QoS profiles. None can block a writer: best effort drops, reliable keeps the last samples (KEEP_LAST) with a
// zero max-blocking time. Reliable writers keep more samples than their control readers: the writer's history is
// the repair window of a reader that missed a sample (a recorder), the reader's depth is what a control loop sees.
#include "participant_impl.hpp"

#include <stdexcept>

namespace alma::runtime {

namespace {
struct ProfileSpec {
  bool reliable;
  bool transient_local;
  int writer_depth;  // KEEP_LAST history of the writer (repair window for reliable readers)
  int reader_depth;  // KEEP_LAST history of the profile's readers
  bool asynchronous;
};

ProfileSpec Spec(QosProfile profile) {
  switch (profile) {
    case QosProfile::kSensor: return {false, false, 5, 5, false};
    case QosProfile::kCommand: return {false, false, 1, 1, false};
    case QosProfile::kState: return {true, false, 256, 1, false};  // 256 ms at 1 kHz (like plan)
    case QosProfile::kPlan: return {true, true, 16, 1, true};     // 256 ms at 62.5 Hz; a late joiner gets up to 16
    case QosProfile::kStatus: return {true, true, 32, 32, false};
    case QosProfile::kDefault: return {true, false, 10, 10, false};
    case QosProfile::kLockstepCommand: return {true, false, 1, 1, true};
  }
  return {true, false, 10, 10, false};
}

// Reliable writers: a heartbeat rides on every sample once the KEEP_LAST history is full; the periodic one (only
// sent while a reader has not acknowledged everything) also repairs the last sample of a burst.
const eprosima::fastrtps::Duration_t kHeartbeatPeriod(0, 100000000);
}  // namespace

const char* QosProfileName(QosProfile profile) {
  switch (profile) {
    case QosProfile::kSensor: return "sensor";
    case QosProfile::kCommand: return "command";
    case QosProfile::kState: return "state";
    case QosProfile::kPlan: return "plan";
    case QosProfile::kStatus: return "status";
    case QosProfile::kDefault: return "default";
    case QosProfile::kLockstepCommand: return "lockstep_command";
  }
  return "default";
}

QosProfile QosProfileFromName(const std::string& name) {
  for (QosProfile p : {QosProfile::kSensor, QosProfile::kCommand, QosProfile::kState, QosProfile::kPlan,
                       QosProfile::kStatus, QosProfile::kDefault, QosProfile::kLockstepCommand}) {
    if (name == QosProfileName(p)) return p;
  }
  throw std::invalid_argument("unknown QoS profile '" + name +
                              "': expected one of sensor, command, state, plan, status, default, lockstep_command");
}

dds::DataWriterQos MakeWriterQos(QosProfile profile) {
  const ProfileSpec spec = Spec(profile);
  dds::DataWriterQos qos = dds::DATAWRITER_QOS_DEFAULT;
  qos.data_sharing().off();  // docs/deploy.md, "Fault handling": a killed peer must not take its readers down
  qos.reliability().kind = spec.reliable ? dds::RELIABLE_RELIABILITY_QOS : dds::BEST_EFFORT_RELIABILITY_QOS;
  qos.reliability().max_blocking_time = eprosima::fastrtps::Duration_t(0, 0);  // never block write()
  qos.durability().kind = spec.transient_local ? dds::TRANSIENT_LOCAL_DURABILITY_QOS : dds::VOLATILE_DURABILITY_QOS;
  qos.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = spec.writer_depth;
  qos.resource_limits().max_samples = spec.writer_depth;
  qos.resource_limits().max_instances = 1;
  qos.resource_limits().max_samples_per_instance = spec.writer_depth;
  if (spec.reliable) qos.reliable_writer_qos().times.heartbeatPeriod = kHeartbeatPeriod;
  qos.publish_mode().kind = spec.asynchronous ? dds::ASYNCHRONOUS_PUBLISH_MODE : dds::SYNCHRONOUS_PUBLISH_MODE;
  qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  return qos;
}

dds::DataReaderQos MakeReaderQos(QosProfile profile) {
  const ProfileSpec spec = Spec(profile);
  dds::DataReaderQos qos = dds::DATAREADER_QOS_DEFAULT;
  qos.data_sharing().off();
  qos.reliability().kind = spec.reliable ? dds::RELIABLE_RELIABILITY_QOS : dds::BEST_EFFORT_RELIABILITY_QOS;
  qos.durability().kind = spec.transient_local ? dds::TRANSIENT_LOCAL_DURABILITY_QOS : dds::VOLATILE_DURABILITY_QOS;
  qos.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = spec.reader_depth;
  qos.resource_limits().max_samples = spec.reader_depth;
  qos.resource_limits().max_instances = 1;
  qos.resource_limits().max_samples_per_instance = spec.reader_depth;
  qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  return qos;
}

}  // namespace alma::runtime
