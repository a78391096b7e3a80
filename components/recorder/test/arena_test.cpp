// The recorder's take path (recorder.cpp OnData): ArenaRawType appends every taken payload to the batch's byte
// arena, exactly and in order, and once the arena has grown to a batch, the next batch of that size (after
// clear()) allocates nothing (tests/support allocation counter).
#include "raw_type.hpp"

#include "alma/testing/allocation_counter.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <vector>

namespace alma::recorder::detail {
namespace {

using eprosima::fastrtps::rtps::SerializedPayload_t;

TEST(RecorderArena, AppendsEveryPayloadAndAllocatesNothingOnceWarm) {
  ArenaRawType type("alma::msg::MpcPlan", 1u << 20);
  // One batch of the stack's sizes: Imu, JointState, JointCommand, RobotState, a 340 kB MpcPlan, ...
  const std::vector<uint32_t> sizes = {148, 532, 808, 840, 340000, 148, 532, 808, 840, 2060};
  std::vector<std::unique_ptr<SerializedPayload_t>> payloads;  // SerializedPayload_t owns a raw buffer
  for (size_t i = 0; i < sizes.size(); ++i) {
    payloads.push_back(std::make_unique<SerializedPayload_t>(sizes[i]));
    for (uint32_t b = 0; b < sizes[i]; ++b) payloads.back()->data[b] = static_cast<uint8_t>(i * 31 + b);
    payloads.back()->length = sizes[i];
  }
  std::vector<uint8_t> arena;
  std::vector<ArenaSample> taken(sizes.size());
  auto take_batch = [&] {
    arena.clear();  // what the writer thread does with a written batch
    for (size_t i = 0; i < payloads.size(); ++i) {
      taken[i].arena = &arena;
      ASSERT_TRUE(type.deserialize(payloads[i].get(), &taken[i]));
    }
  };
  alma::testing::StartCountingAllocations();
  take_batch();  // warm-up: the arena grows (and the counter sees it)
  EXPECT_GT(alma::testing::StopCountingAllocations(), 0u);
  alma::testing::StartCountingAllocations();
  for (int batch = 0; batch < 100; ++batch) take_batch();
  EXPECT_EQ(alma::testing::StopCountingAllocations(), 0u);
  size_t offset = 0;
  for (size_t i = 0; i < sizes.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(taken[i].offset, offset);
    EXPECT_EQ(taken[i].size, sizes[i]);
    for (uint32_t b = 0; b < sizes[i]; b += 97) {
      ASSERT_EQ(arena[taken[i].offset + b], static_cast<uint8_t>(i * 31 + b));
    }
    offset += sizes[i];
  }
  EXPECT_EQ(arena.size(), offset);
  EXPECT_EQ(type.getSerializedSizeProvider(&taken[4])(), 340000u);
}

TEST(RecorderArena, RefusesASampleWithoutArenaAndNeverSerializes) {
  ArenaRawType type("alma::msg::Imu", 1024);
  SerializedPayload_t payload(16);
  payload.length = 16;
  ArenaSample sample;  // no arena set
  EXPECT_FALSE(type.deserialize(&payload, &sample));
  EXPECT_FALSE(type.serialize(&sample, &payload));  // the recorder's readers never write
}

}  // namespace
}  // namespace alma::recorder::detail
