// Component replay (issue 7, item 4): a run of the estimator is recorded (its inputs Imu + JointState and its
// output RobotState), the recorded inputs are played into a fresh estimator, and its outputs are compared with
// the recorded ones, sample by sample, matched by the input stamp.
#include "alma/estimator/estimator_component.hpp"
#include "alma/recorder/dds.hpp"
#include "alma/runtime/host.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/registry.hpp"
#include "alma/runtime/subscription.hpp"
#include "alma/runtime/testing.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <cmath>
#include <map>
#include <mutex>
#include <thread>

ALMA_REGISTER_COMPONENT(alma::estimator::EstimatorComponent, "estimator", "state estimator (replay test registration)");

namespace alma::recorder {
namespace {

using namespace alma::runtime;

constexpr uint64_t kPeriodNs = 20'000'000;  // 50 Hz inputs, far below the estimator's 2 kHz loop
constexpr int kSamples = 100;
const char* kParams = "rate_hz: 2000\nground_height: 0.03\nconvergence_updates: 50";

struct Output {
  std::array<double, 3> p, v;
  std::array<double, 4> q;
  bool valid;
};

Output FromMessage(const msg::RobotState& m) {
  Output o;
  for (int i = 0; i < 3; ++i) o.p[i] = m.base_position()[i], o.v[i] = m.base_linear_velocity()[i];
  for (int i = 0; i < 4; ++i) o.q[i] = m.base_orientation()[i];
  o.valid = m.valid();
  return o;
}

void FillInputs(uint64_t k, msg::Imu& imu, msg::JointState& js) {
  const uint64_t stamp = 1'000'000'000ull + k * kPeriodNs;
  const double t = 1e-9 * static_cast<double>(stamp);
  FillHeader(imu.header(), stamp, k, "base");
  imu.orientation() = {0.0, 0.0, 0.0, 1.0};
  imu.angular_velocity() = {0.02 * std::sin(3 * t), 0.01 * std::cos(2 * t), 0.0};
  imu.linear_acceleration() = {0.05 * std::sin(5 * t), 0.0, 9.81 + 0.1 * std::cos(4 * t)};
  imu.orientation_valid(true);
  FillHeader(js.header(), stamp, k, "");
  for (int leg = 0; leg < 4; ++leg) {
    js.q()[3 * leg] = 0.0;
    js.q()[3 * leg + 1] = leg < 2 ? 0.6 : -0.6;
    js.q()[3 * leg + 2] = leg < 2 ? -1.2 : 1.2;
  }
  js.q()[14] = 2.0;
  js.q()[16] = 0.6;
}

/// Outputs of the estimator by input stamp, collected on the test side.
struct Collector {
  std::mutex mutex;
  std::map<uint64_t, Output> by_stamp;
  void Add(const msg::RobotState& m) {
    std::lock_guard<std::mutex> lock(mutex);
    by_stamp[m.header().stamp_ns()] = FromMessage(m);
  }
  size_t Size() {
    std::lock_guard<std::mutex> lock(mutex);
    return by_stamp.size();
  }
};

bool WaitStable(Collector& c, size_t at_least) {
  return testkit::WaitUntil([&] {
    const size_t n = c.Size();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    return n >= at_least && c.Size() == n;
  });
}

TEST(ComponentReplay, EstimatorReproducesItsRecordedOutputs) {
  testkit::ShmGuard shm;
  const std::string path = ::testing::TempDir() + "/component_replay_" + std::to_string(getpid()) + ".mcap";
  Participant test_side("test", testkit::IsolatedTransport());
  Collector recorded_live;

  // 1. The run: inputs from this test, the estimator in a host, the recorder taps inputs and output.
  {
    RecorderOptions options;
    options.path = path;
    options.topics = {"/alma/imu", "/alma/joint_state", "/alma/robot_state"};
    Recorder recorder(options);
    Publisher<msg::Imu> imu_pub(test_side, "/alma/imu", QosProfile::kSensor);
    Publisher<msg::JointState> js_pub(test_side, "/alma/joint_state", QosProfile::kSensor);
    Subscription<msg::RobotState> out(test_side, "/alma/robot_state", QosProfile::kState,
                                      [&](const msg::RobotState& m) { recorded_live.Add(m); });
    Participant host_side("host", testkit::IsolatedTransport());
    ComponentHost host(host_side);
    host.Add({"estimator", "estimator", YAML::Load(kParams), "<test>", ""});
    host.Start();
    ASSERT_TRUE(testkit::WaitUntil([&] {
      return imu_pub.MatchedSubscriptions() >= 2 && js_pub.MatchedSubscriptions() >= 2 &&
             out.MatchedPublishers() >= 1 && recorder.MissingTopics().empty();
    }));
    // Matching is not symmetric in time: let the estimator's readers match the writers too.
    std::this_thread::sleep_for(std::chrono::seconds(1));
    msg::Imu imu{};
    msg::JointState js{};
    const uint64_t t0 = SteadyNowNs();
    for (uint64_t k = 0; k < kSamples; ++k) {
      while (SteadyNowNs() < t0 + k * kPeriodNs) std::this_thread::sleep_for(std::chrono::microseconds(200));
      FillInputs(k, imu, js);
      js_pub.Publish(js);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));  // JointState first, as a driver sends them
      imu_pub.Publish(imu);
      // Lockstep: the recorded run must not depend on this machine's load (the estimator polls the newest
      // sample; a stalled loop would integrate two periods at once).
      const uint64_t stamp = imu.header().stamp_ns();
      ASSERT_TRUE(testkit::WaitUntil([&] {
        std::lock_guard<std::mutex> lock(recorded_live.mutex);
        return recorded_live.by_stamp.count(stamp) > 0;
      }, testkit::kGenerousTimeout, std::chrono::milliseconds(1))) << "no output for input " << k;
    }
    ASSERT_TRUE(WaitStable(recorded_live, kSamples / 2));
    host.RequestStop();
    host.Join();
    recorder.Stop();
  }

  // 2. Replay the recorded inputs (not the outputs) into a fresh estimator.
  auto replay = [&](Collector& replayed) {
    Subscription<msg::RobotState> out(test_side, "/alma/robot_state", QosProfile::kState,
                                      [&](const msg::RobotState& m) { replayed.Add(m); });
    Participant host_side("host2", testkit::IsolatedTransport());
    ComponentHost host(host_side);
    host.Add({"estimator", "estimator", YAML::Load(kParams), "<test>", ""});
    host.Start();
    ASSERT_TRUE(testkit::WaitUntil([&] { return out.MatchedPublishers() >= 1; }));
    PlayOptions play;
    play.path = path;
    play.topics = {"/alma/imu", "/alma/joint_state"};
    play.wait_for_subscribers_s = 20;
    play.rate = 0.25;  // 80 ms between inputs: room for a loaded machine
    const PlayResult r = Play(play);
    EXPECT_EQ(r.published, 2u * kSamples);
    EXPECT_EQ(r.writers, 2u);
    ASSERT_TRUE(WaitStable(replayed, kSamples / 2));
    host.RequestStop();
    host.Join();
  };

  // 3. The recorded outputs, read back from the file, against the replayed ones.
  std::map<uint64_t, Output> from_file;
  {
    mcap::MappedFile file(path);
    std::map<uint16_t, std::string> topic_of;
    mcap::Visitor v;
    v.channel = [&](const mcap::Channel& c) { topic_of[c.id] = c.topic; };
    v.message = [&](const mcap::Message& m) {
      if (topic_of[m.channel_id] != "/alma/robot_state") return;
      std::string json, error;
      ASSERT_TRUE(DecodeToJson("alma::msg::RobotState", m.data, m.size, json, error)) << error;
      const auto j = nlohmann::json::parse(json);
      Output o;
      for (int i = 0; i < 3; ++i) {
        o.p[i] = j["base_position"][i];
        o.v[i] = j["base_linear_velocity"][i];
      }
      for (int i = 0; i < 4; ++i) o.q[i] = j["base_orientation"][i];
      o.valid = j["valid"];
      from_file[j["header"]["stamp_ns"].get<uint64_t>()] = o;
    };
    const mcap::ScanResult scan = mcap::Scan(file.Data(), file.Size(), v);
    ASSERT_TRUE(scan.complete && scan.error.empty()) << scan.error;
  }
  // What the recorder wrote is what the live subscriber saw.
  EXPECT_EQ(from_file.size(), recorded_live.Size());
  // Compare up to the first input either run skipped (the estimator polls the newest sample: a stall of its
  // loop longer than the input period would integrate two periods at once and the runs would part from there).
  // The recorded run is in lockstep; a replay that skipped an input on this loaded machine is repeated.
  size_t compared = 0;
  for (int attempt = 0; attempt < 3 && compared < from_file.size(); ++attempt) {
    Collector replayed;
    replay(replayed);
    compared = 0;
    uint64_t expected = 1'000'000'000ull;
    for (const auto& [stamp, rec] : from_file) {
      if (stamp != expected) break;
      expected += kPeriodNs;
      auto it = replayed.by_stamp.find(stamp);
      if (it == replayed.by_stamp.end()) break;
      const Output& rep = it->second;
      for (int i = 0; i < 3; ++i) {
        ASSERT_NEAR(rep.p[i], rec.p[i], 1e-9) << "stamp " << stamp << " position " << i;
        ASSERT_NEAR(rep.v[i], rec.v[i], 1e-9) << "stamp " << stamp << " velocity " << i;
      }
      for (int i = 0; i < 4; ++i) ASSERT_NEAR(rep.q[i], rec.q[i], 1e-9) << "stamp " << stamp;
      ASSERT_EQ(rep.valid, rec.valid) << "stamp " << stamp;
      ++compared;
    }
    std::printf("replay %d: compared %zu of %zu recorded outputs (replayed %zu)\n", attempt, compared,
                from_file.size(), replayed.by_stamp.size());
  }
  EXPECT_EQ(compared, from_file.size());
  // The estimator moved: the comparison is not between constants.
  ASSERT_FALSE(from_file.empty());
  EXPECT_TRUE(from_file.rbegin()->second.valid);
  EXPECT_NE(from_file.begin()->second.v[2], from_file.rbegin()->second.v[2]);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace alma::recorder
