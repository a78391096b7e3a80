// Typed publisher/subscription: delivery, latest-value cache, callbacks, large bounded messages, errors.
#include "alma/runtime/messages.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/subscription.hpp"
#include "alma/runtime/testing.hpp"

#include <gtest/gtest.h>

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <thread>
#include <vector>

using namespace alma::runtime;
using alma::msg::JointState;

namespace {
const std::chrono::milliseconds kTimeout = testkit::kGenerousTimeout;

template <class P, class S>
void WaitMatched(P& pub, S& sub) {
  ASSERT_TRUE(testkit::WaitUntil([&] { return pub.MatchedSubscriptions() > 0 && sub.MatchedPublishers() > 0; }));
}
}  // namespace

TEST(PubSub, DeliversJointStateWithCacheAndCallback) {
  testkit::ShmGuard shm;
  Participant pub_side("pub", testkit::IsolatedTransport());
  Participant sub_side("sub", testkit::IsolatedTransport());
  std::atomic<int> callbacks{0};
  std::atomic<uint64_t> last_seq{0};
  Subscription<JointState> sub(sub_side, "/test/joint_state", QosProfile::kSensor, [&](const JointState& m) {
    last_seq = m.header().seq();
    ++callbacks;
  });
  Publisher<JointState> pub(pub_side, "/test/joint_state", QosProfile::kSensor);
  WaitMatched(pub, sub);
  JointState out;
  EXPECT_FALSE(sub.Latest(out));
  JointState m{};
  for (uint64_t i = 0; i < 20; ++i) {
    FillHeader(m.header(), WallNowNs(), i, "base");
    for (size_t j = 0; j < alma::msg::NUM_JOINTS; ++j) m.q()[j] = static_cast<double>(i) + 0.01 * j;
    ASSERT_TRUE(pub.Publish(m));
    // Best effort: wait for each so the test does not depend on queue depth.
    ASSERT_TRUE(sub.WaitForCount(i + 1, kTimeout)) << "sample " << i;
  }
  ASSERT_TRUE(sub.Latest(out));
  EXPECT_EQ(out.header().seq(), 19u);
  EXPECT_EQ(FrameId(out.header()), "base");
  EXPECT_DOUBLE_EQ(out.q()[17], 19.17);
  EXPECT_EQ(callbacks.load(), 20);
  EXPECT_EQ(last_seq.load(), 19u);
  EXPECT_GT(sub.LastArrivalNs(), 0u);
}

TEST(PubSub, LargeMpcPlanRoundTrip) {
  testkit::ShmGuard shm;
  Participant pub_side("planner", testkit::IsolatedTransport());
  Participant sub_side("wbc", testkit::IsolatedTransport());
  Subscription<alma::msg::MpcPlan> sub(sub_side, "/test/plan", QosProfile::kPlan);
  Publisher<alma::msg::MpcPlan> pub(pub_side, "/test/plan", QosProfile::kPlan);
  WaitMatched(pub, sub);
  alma::msg::MpcPlan plan;
  plan.nodes(100);
  plan.nx(50);
  plan.nu(60);
  plan.dt(0.01);
  plan.x().resize(100 * 50);
  plan.u().resize(100 * 60);
  for (size_t i = 0; i < plan.x().size(); ++i) plan.x()[i] = 1e-3 * static_cast<double>(i);
  for (size_t i = 0; i < plan.u().size(); ++i) plan.u()[i] = -1e-3 * static_cast<double>(i);
  plan.foot_contact(std::vector<uint8_t>(100, 0x0f));
  plan.manip_contact(std::vector<uint8_t>(100, 0x01));
  plan.has_gains(true);
  plan.gain_nodes(16);
  plan.gains().assign(16 * 60 * 50, 0.5);
  ASSERT_TRUE(pub.Publish(plan));
  ASSERT_TRUE(sub.WaitForCount(1, kTimeout));
  alma::msg::MpcPlan out;
  ASSERT_TRUE(sub.Latest(out));
  EXPECT_EQ(out.x().size(), 5000u);
  EXPECT_DOUBLE_EQ(out.x()[4999], 4.999);
  EXPECT_DOUBLE_EQ(out.u()[5999], -5.999);
  EXPECT_EQ(out.gains().size(), 48000u);
  EXPECT_EQ(out.foot_contact()[99], 0x0f);
}

TEST(PubSub, LateJoinerGetsLastPlan) {
  Participant pub_side("planner", testkit::IsolatedTransport());
  Publisher<alma::msg::TaskReference> pub(pub_side, "/test/task", QosProfile::kPlan);
  alma::msg::TaskReference task{};
  task.alpha({1.0, 0.0, 0.5});
  ASSERT_TRUE(pub.Publish(task));
  Participant sub_side("late", testkit::IsolatedTransport());
  Subscription<alma::msg::TaskReference> sub(sub_side, "/test/task", QosProfile::kPlan);
  ASSERT_TRUE(sub.WaitForCount(1, kTimeout));
  alma::msg::TaskReference out;
  ASSERT_TRUE(sub.Latest(out));
  EXPECT_DOUBLE_EQ(out.alpha()[2], 0.5);
}

TEST(PubSub, LateJoinerGetsNewestPlanFromABoundedHistory) {
  // The plan writer keeps its last 16 samples (repair window, transient local): a late control reader (depth 1)
  // ends on the newest and never sees anything older than the writer's history.
  testkit::ShmGuard shm;
  Participant pub_side("planner", testkit::IsolatedTransport());
  Publisher<alma::msg::TaskReference> pub(pub_side, "/test/task_history", QosProfile::kPlan);
  alma::msg::TaskReference task{};
  for (uint64_t i = 0; i < 20; ++i) {
    FillHeader(task.header(), WallNowNs(), i, "");
    ASSERT_TRUE(pub.Publish(task));
  }
  Participant sub_side("late", testkit::IsolatedTransport());
  std::mutex mutex;
  std::vector<uint64_t> seen;
  Subscription<alma::msg::TaskReference> sub(sub_side, "/test/task_history", QosProfile::kPlan,
                                             [&](const alma::msg::TaskReference& m) {
                                               std::lock_guard<std::mutex> lock(mutex);
                                               seen.push_back(m.header().seq());
                                             });
  ASSERT_TRUE(testkit::WaitUntil([&] {
    alma::msg::TaskReference out;
    return sub.Latest(out) && out.header().seq() == 19u;
  }));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_FALSE(seen.empty());
  EXPECT_LE(seen.size(), 16u);
  EXPECT_GE(seen.front(), 4u);  // nothing older than the writer's 16-sample history
  EXPECT_EQ(seen.back(), 19u);
}

TEST(PubSub, ReliableStatePublishNeverBlocksOnAStalledReader) {
  // A reliable reader in a stopped process (SIGSTOP: a descheduled recorder or component): the state writer's
  // history (256) fills with unacknowledged samples and KEEP_LAST replaces the oldest; Publish() never waits. Once
  // the reader runs again it catches up to the newest sample. (A separate process: within one process Fast DDS
  // delivers on the writer's thread.)
  testkit::ShmGuard shm;
  Participant pub_side("estimator", testkit::IsolatedTransport());
  Publisher<alma::msg::RobotState> pub(pub_side, "/test/robot_state", QosProfile::kState);
  const std::string log = ::testing::TempDir() + "/pubsub_stalled_" + std::to_string(getpid()) + ".log";
  testkit::ChildProcess reader({testkit::AlmaExecutable(), "topic", "echo", "/test/robot_state", "--qos", "state",
                                "--json-lines"},
                               log);
  ASSERT_TRUE(testkit::WaitUntil([&] { return pub.MatchedSubscriptions() > 0; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the reader's side of the matching
  reader.Signal(SIGSTOP);
  alma::msg::RobotState m{};
  const auto start = std::chrono::steady_clock::now();
  for (uint64_t i = 0; i < 2000; ++i) {
    FillHeader(m.header(), WallNowNs(), i, "world");
    ASSERT_TRUE(pub.Publish(m)) << "sample " << i;
  }
  // Not a performance assertion: 2000 writes must not wait for the stopped reader (generous bound).
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
  reader.Signal(SIGCONT);
  auto read_log = [&] {
    std::ifstream in(log);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  EXPECT_TRUE(testkit::WaitUntil([&] { return read_log().find("\"seq\":1999") != std::string::npos; }))
      << read_log().substr(0, 2000);
  std::remove(log.c_str());
}

TEST(PubSub, PublishNeverBlocksWithoutReaders) {
  Participant p("lonely", testkit::IsolatedTransport());
  Publisher<JointState> pub(p, "/test/nobody", QosProfile::kState);
  JointState m{};
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 1000; ++i) ASSERT_TRUE(pub.Publish(m));
  // Not a timing assertion on performance: 1000 writes must simply not wait for anything (generous bound).
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
}

// The lockstep command profile: reliable and asynchronous, so WaitForAsyncDeliveries covers it; once the wait
// returns, the reader has the sample. (Between two participants of one process the delivery is immediate with the
// best-effort command profile too; the race it closes, a lockstep answer overtaking the command, is between
// processes: docs/runtime.md, "Simulation clock".)
TEST(PubSub, LockstepCommandIsAcknowledgedBeforeTheWaitReturns) {
  testkit::ShmGuard shm;
  Participant pub_side("pub", testkit::IsolatedTransport());
  Participant sub_side("sub", testkit::IsolatedTransport());
  Subscription<alma::msg::JointCommand> sub(sub_side, "/test/joint_command", QosProfile::kLockstepCommand);
  Publisher<alma::msg::JointCommand> pub(pub_side, "/test/joint_command", QosProfile::kLockstepCommand);
  WaitMatched(pub, sub);
  alma::msg::JointCommand m{}, out{};
  for (uint64_t i = 0; i < 100; ++i) {
    FillHeader(m.header(), WallNowNs(), i, "base");
    ASSERT_TRUE(pub.Publish(m));
    ASSERT_TRUE(pub_side.WaitForAsyncDeliveries(10.0)) << "sample " << i;
    ASSERT_EQ(sub.Count(), i + 1) << "sample " << i;
    ASSERT_TRUE(sub.Latest(out));
    ASSERT_EQ(out.header().seq(), i);
  }
  EXPECT_EQ(QosProfileFromName("lockstep_command"), QosProfile::kLockstepCommand);
  EXPECT_STREQ(QosProfileName(QosProfile::kLockstepCommand), "lockstep_command");
}

TEST(PubSub, Errors) {
  Participant p("errors", testkit::IsolatedTransport());
  EXPECT_THROW(Publisher<JointState>(p, "/bad//name", QosProfile::kSensor), std::invalid_argument);
  EXPECT_THROW(Publisher<JointState>(p, "/alma/joint-state", QosProfile::kSensor), std::invalid_argument);
  Publisher<JointState> js(p, "/test/typed", QosProfile::kSensor);
  EXPECT_THROW(Publisher<alma::msg::Imu>(p, "/test/typed", QosProfile::kSensor), std::invalid_argument);
  EXPECT_EQ(QosProfileFromName("plan"), QosProfile::kPlan);
  EXPECT_THROW(QosProfileFromName("fast"), std::invalid_argument);
}
