// Real-time path: the wrappers add no heap allocation. Subscription::Latest() allocates nothing (with a matched,
// delivering writer), and Publisher::Publish() allocates exactly as much as a plain Fast DDS DataWriter::write() of
// the same sample with the same QoS. The write comparison is made without matched readers: in one process Fast DDS
// delivers intra-process, sometimes on the writer's thread and sometimes not, so the reader's work would be counted
// on one side only. Heap allocations on the calling thread are counted by replacing the global operator new.
#include "alma/runtime/messages.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/subscription.hpp"
#include "alma/runtime/testing.hpp"
#include "../src/participant_impl.hpp"

#include "alma/msg/JointCommandPubSubTypes.h"
#include "alma/msg/JointStatePubSubTypes.h"
#include "alma/msg/RobotStatePubSubTypes.h"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <gtest/gtest.h>

#include <cstdlib>
#include <new>

namespace {
thread_local bool counting = false;
thread_local long allocations = 0;
}  // namespace

void* operator new(std::size_t size) {
  if (counting) ++allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace alma::runtime;

namespace {
constexpr int kWrites = 2000;

template <class F>
long Count(F&& f) {
  counting = true;
  allocations = 0;
  f();
  counting = false;
  return allocations;
}

struct Counts {
  long publish = 0, raw_write = 0, latest = 0;
};

template <class T, class PubSubT>
Counts Measure(QosProfile profile, const std::string& topic) {
  Counts c;
  Participant pub_side("alloc_pub", testkit::IsolatedTransport());
  Participant sub_side("alloc_sub", testkit::IsolatedTransport());
  Subscription<T> sub(sub_side, topic, profile);
  Publisher<T> pub(pub_side, topic, profile);
  // Plain Fast DDS writer on a second topic, same participant QoS and writer QoS, also matched to a reader.
  namespace dds = eprosima::fastdds::dds;
  TransportConfig config = testkit::IsolatedTransport();
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipant* raw = factory->create_participant(config.domain_id, MakeParticipantQos("alloc_raw", config));
  dds::TypeSupport type(new PubSubT());
  type.register_type(raw);
  dds::Topic* raw_topic = raw->create_topic(topic + "_unread", type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
  dds::DataWriter* writer = raw->create_publisher(dds::PUBLISHER_QOS_DEFAULT)->create_datawriter(raw_topic, MakeWriterQos(profile));
  Publisher<T> unread(pub_side, topic + "_unread_runtime", profile);  // no reader, like the raw writer
  EXPECT_TRUE(testkit::WaitUntil([&] { return pub.MatchedSubscriptions() > 0 && sub.MatchedPublishers() > 0; }));
  T message{};
  T latest{};
  for (int i = 0; i < 200; ++i) {  // warm-up: pools, caches
    pub.Publish(message);
    unread.Publish(message);
    writer->write(&message);
  }
  EXPECT_TRUE(sub.WaitForCount(1, testkit::kGenerousTimeout));
  // Interleaved, so that any state that builds up over the run affects both the same way.
  for (int i = 0; i < kWrites; ++i) {
    c.publish += Count([&] { unread.Publish(message); });
    c.raw_write += Count([&] { writer->write(&message); });
  }
  for (int i = 0; i < kWrites; ++i) {
    pub.Publish(message);  // keeps samples arriving; only Latest() is counted
    c.latest += Count([&] { sub.Latest(latest); });
  }
  raw->delete_contained_entities();
  factory->delete_participant(raw);
  return c;
}
}  // namespace

TEST(Allocation, JointStateWrappersAddNothing) {
  testkit::ShmGuard shm;
  const Counts c = Measure<alma::msg::JointState, alma::msg::JointStatePubSubType>(QosProfile::kSensor, "/test/alloc_js");
  EXPECT_EQ(c.latest, 0);
  EXPECT_EQ(c.publish, c.raw_write);
  std::printf("JointState (sensor): %.2f allocations per Publish, %.2f per plain write, %.2f per Latest\n",
              static_cast<double>(c.publish) / kWrites, static_cast<double>(c.raw_write) / kWrites,
              static_cast<double>(c.latest) / kWrites);
}

TEST(Allocation, JointCommandWrappersAddNothing) {
  testkit::ShmGuard shm;
  const Counts c =
      Measure<alma::msg::JointCommand, alma::msg::JointCommandPubSubType>(QosProfile::kCommand, "/test/alloc_cmd");
  EXPECT_EQ(c.latest, 0);
  EXPECT_EQ(c.publish, c.raw_write);
}

TEST(Allocation, RobotStateWrappersAddNothing) {
  testkit::ShmGuard shm;
  const Counts c = Measure<alma::msg::RobotState, alma::msg::RobotStatePubSubType>(QosProfile::kState, "/test/alloc_rs");
  EXPECT_EQ(c.latest, 0);
  EXPECT_EQ(c.publish, c.raw_write);
  std::printf("RobotState (state): %.2f allocations per Publish, %.2f per plain write\n",
              static_cast<double>(c.publish) / kWrites, static_cast<double>(c.raw_write) / kWrites);
}

TEST(Allocation, CounterWorks) {
  const long n = Count([] { delete new std::vector<double>(100); });
  EXPECT_EQ(n, 2);  // the vector object and its buffer
}
