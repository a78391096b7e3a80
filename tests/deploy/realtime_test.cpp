// Real-time execution (RealtimeOptions::one_thread): the grouped components are stepped by one thread, in launch
// order, each at its own rate, with SCHED_FIFO when permitted (a warning, not a failure, otherwise); their
// ComponentStatus (cycles, overruns, wake-up lateness) is still reported. Launch-file syntax and its errors.
#include "alma/runtime/demo_components.hpp"
#include "alma/runtime/host.hpp"
#include "alma/runtime/launch.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/subscription.hpp"
#include "alma/runtime/testing.hpp"

#include <gtest/gtest.h>

#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

using namespace alma::runtime;

namespace {

constexpr size_t kTrace = 20000;

// Shared trace of (component index) in step order, written by the stepping thread only.
struct Trace {
  std::array<int, kTrace> who{};
  std::atomic<size_t> n{0};
  std::atomic<int> policy_seen{-1};
  std::atomic<bool> other_thread{false};
  std::thread::id stepping{};
  std::atomic<bool> have_thread{false};
};

class Recorder : public Component {
 public:
  Recorder(const ComponentContext& c, Trace& trace, int index, double rate) : Component(c), trace_(trace),
      index_(index), rate_(rate) {}

 protected:
  void OnConfigure(const Params&) override { SetRate(rate_); }
  StepStatus Step(const StepContext&) override {
    const auto self = std::this_thread::get_id();
    if (!trace_.have_thread.exchange(true)) trace_.stepping = self;
    else if (trace_.stepping != self) trace_.other_thread = true;
    int policy = 0;
    sched_param sp{};
    pthread_getschedparam(pthread_self(), &policy, &sp);
    trace_.policy_seen = policy;
    const size_t k = trace_.n.fetch_add(1);
    if (k < kTrace) trace_.who[k] = index_;
    return StepStatus::Ok();
  }

 private:
  Trace& trace_;
  int index_;
  double rate_;
};

TEST(RealtimeTest, OneThreadStepsInLaunchOrderAtEachRate) {
  testkit::ShmGuard shm;
  Participant participant("rt_test", testkit::IsolatedTransport());
  Subscription<alma::msg::ComponentStatus> status(participant, kComponentStatusTopic, QosProfile::kStatus);
  Trace trace;
  ComponentHost::Options options;
  options.rt.one_thread = true;
  options.rt.priority = 80;
  options.rt.cpu = 0;
  ComponentHost host(participant, ComponentRegistry::Global(), options);
  auto ctx = [&](const char* name) { return ComponentContext{name, "recorder_test", &participant}; };
  host.Add(std::make_unique<Recorder>(ctx("estimator"), trace, 0, 1000.0));
  host.Add(std::make_unique<Recorder>(ctx("wbc"), trace, 1, 1000.0));
  host.Add(std::make_unique<Recorder>(ctx("joint_driver"), trace, 2, 500.0));
  host.Start();
  ASSERT_TRUE(testkit::WaitUntil([&] { return trace.n.load() >= 1500; })) << trace.n.load();
  // The group thread reports every grouped component's status (cycles counted there).
  ASSERT_TRUE(testkit::WaitUntil([&] {
    alma::msg::ComponentStatus s;
    return status.Latest(s) && s.cycles() > 0;
  }));
  host.RequestStop();
  host.Join();
  EXPECT_FALSE(host.AnyFailed());
  EXPECT_FALSE(trace.other_thread.load()) << "components stepped from more than one thread";
  EXPECT_NE(trace.stepping, std::this_thread::get_id());
  if (geteuid() == 0) {
    EXPECT_EQ(trace.policy_seen.load(), SCHED_FIFO);
  }

  // Order: every tick steps estimator then wbc, and the 500 Hz joint driver after the wbc every other tick.
  const size_t n = std::min(trace.n.load(), kTrace);
  size_t counts[3] = {0, 0, 0};
  for (size_t k = 0; k < n; ++k) {
    const int w = trace.who[k];
    ++counts[w];
    if (w == 1) {
      ASSERT_TRUE(k > 0 && trace.who[k - 1] == 0) << "wbc not right after the estimator at " << k;
    }
    if (w == 2) {
      ASSERT_TRUE(k > 0 && trace.who[k - 1] == 1) << "joint driver not right after the wbc at " << k;
    }
    if (w == 0 && k > 0) {
      ASSERT_NE(trace.who[k - 1], 0) << "estimator stepped twice in one tick at " << k;
    }
  }
  EXPECT_LE(counts[1], counts[0]);
  EXPECT_GE(counts[1] + 1, counts[0]);
  EXPECT_NEAR(static_cast<double>(counts[2]), counts[0] / 2.0, 2.0) << "joint driver at half the rate";
}

// Subscription::Latest() hand-over (triple buffer): a reader polling while the DDS thread delivers never sees a
// torn sample (all fields of one sample agree) and never goes back in time.
TEST(RealtimeTest, LatestHandOverIsConsistentAndMonotonic) {
  testkit::ShmGuard shm;
  Participant writer_side("rt_handover_w", testkit::IsolatedTransport());
  Participant reader_side("rt_handover_r", testkit::IsolatedTransport());
  Publisher<alma::msg::JointState> pub(writer_side, "/alma/rt_handover", QosProfile::kState);
  Subscription<alma::msg::JointState> sub(reader_side, "/alma/rt_handover", QosProfile::kState);
  ASSERT_TRUE(testkit::WaitUntil([&] { return pub.MatchedSubscriptions() == 1 && sub.MatchedPublishers() == 1; }));
  std::atomic<bool> done{false};
  std::thread writer([&] {
    alma::msg::JointState js{};
    for (uint64_t k = 1; k <= 3000; ++k) {
      js.header().seq(k);
      for (auto& q : js.q()) q = static_cast<double>(k);
      pub.Publish(js);
      if (k % 64 == 0) std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    done = true;
  });
  alma::msg::JointState got{};
  uint64_t last = 0, reads = 0;
  bool torn = false, backwards = false;
  const auto deadline = std::chrono::steady_clock::now() + testkit::kGenerousTimeout;
  while (std::chrono::steady_clock::now() < deadline && !(done && last == 3000)) {
    if (!sub.Latest(got)) continue;
    ++reads;
    for (double q : got.q()) torn = torn || q != static_cast<double>(got.header().seq());
    backwards = backwards || got.header().seq() < last;
    last = got.header().seq();
  }
  writer.join();
  EXPECT_FALSE(torn) << "a sample mixed two publications";
  EXPECT_FALSE(backwards) << "Latest() returned an older sample after a newer one";
  EXPECT_GT(reads, 0u);
  EXPECT_EQ(last, 3000u) << "the newest sample was not handed over";
}

const ComponentRegistry& DemoRegistry() {
  static ComponentRegistry registry = [] {
    ComponentRegistry r;
    demo::RegisterDemoComponents(r);
    return r;
  }();
  return registry;
}

std::string WriteLaunch(const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("alma_rt_launch_" + std::to_string(getpid()) + ".yaml");
  std::ofstream(path) << text;
  return path.string();
}

TEST(RealtimeTest, LaunchFileRealtimeMap) {
  const std::string path = WriteLaunch(
      "processes:\n"
      "  - name: control\n"
      "    realtime: {priority: 80, cpu: 1, lock_memory: true, one_thread: true}\n"
      "    components: [{name: talker, type: demo_talker}]\n"
      "  - name: planning\n"
      "    realtime: {priority: 20}\n"
      "    components: [{name: listener, type: demo_listener}]\n"
      "  - name: plain\n"
      "    realtime: true\n"
      "    components: [{name: l2, type: demo_listener}]\n");
  const LaunchFile launch = LoadLaunchFile(path, DemoRegistry());
  ASSERT_EQ(launch.processes.size(), 3u);
  const RealtimeOptions& c = launch.processes[0].rt;
  EXPECT_TRUE(launch.processes[0].realtime);
  EXPECT_EQ(c.priority, 80);
  EXPECT_EQ(c.cpu, 1);
  EXPECT_TRUE(c.lock_memory);
  EXPECT_TRUE(c.one_thread);
  EXPECT_EQ(launch.processes[1].rt.priority, 20);
  EXPECT_FALSE(launch.processes[1].rt.one_thread);
  EXPECT_EQ(launch.processes[1].rt.cpu, -1);
  EXPECT_TRUE(launch.processes[2].realtime);
  EXPECT_EQ(launch.processes[2].rt.priority, 0);  // `true`: the executor's default priority 50
  std::filesystem::remove(path);
}

TEST(RealtimeTest, LaunchFileRealtimeErrorsNameTheKey) {
  const std::string path = WriteLaunch(
      "processes:\n"
      "  - name: control\n"
      "    realtime: {priority: 150, cpus: 1}\n"
      "    components: [{name: talker, type: demo_talker}]\n");
  try {
    LoadLaunchFile(path, DemoRegistry());
    FAIL() << "accepted";
  } catch (const ParamError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("processes[0].realtime.priority"), std::string::npos) << what;
    EXPECT_NE(what.find("processes[0].realtime.cpus"), std::string::npos) << what;
  }
  std::filesystem::remove(path);
}

TEST(RealtimeTest, RealtimeDemoLaunchRuns) {
  // config/launch/realtime_demo.yaml: one SCHED_FIFO thread for talker + listener (the listeners fail the launch
  // if fewer than 200 samples/s arrive), a lower-priority monitor process.
  testkit::ShmGuard shm;
  testkit::IsolatedDomainId();
  std::string output;
  const int rc = testkit::RunCommand({testkit::AlmaExecutable(), "launch",
                                      std::string(ALMA_SOURCE_DIR) + "/config/launch/realtime_demo.yaml",
                                      "--duration", "5"}, &output);
  EXPECT_EQ(rc, 0) << output;
  if (geteuid() == 0) {
    EXPECT_EQ(output.find("not permitted"), std::string::npos) << output;
  }
}

}  // namespace
