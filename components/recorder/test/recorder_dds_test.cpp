// The recorder over DDS, as users run it (`alma bag ...` processes): no loss at the stack's rates, kill -9 and
// recovery, play, export, plot, and clear errors for bad input.
#include "alma/recorder/bag_info.hpp"
#include "alma/recorder/dds.hpp"
#include "alma/runtime/subscription.hpp"
#include "alma/runtime/testing.hpp"
#include "synthetic_stack.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>

namespace alma::recorder {
namespace {

using namespace alma::runtime;
using testing::SyntheticStack;

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/recorder_dds_test_" + std::to_string(getpid()) + "_" + name;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::vector<std::string> RecordArgs(const std::string& path, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {testkit::AlmaExecutable(), "bag", "record", "-o", path};
  for (const auto& t : SyntheticStack::Topics()) args.push_back(t);
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

/// Runs the Foxglove-reader validation (tests/bag/js/validate.mjs); false when its npm packages are missing.
bool NodeValidate(const std::string& path, nlohmann::json& out) {
  const std::string dir = std::string(ALMA_SOURCE_DIR) + "/tests/bag";
  if (access((dir + "/node_modules/@mcap/core").c_str(), F_OK) != 0) return false;
  std::string output;
  const int rc = testkit::RunCommand({"node", dir + "/js/validate.mjs", path}, &output, std::chrono::seconds(120));
  EXPECT_EQ(rc, 0) << output;
  const size_t brace = output.find('{');
  out = nlohmann::json::parse(brace == std::string::npos ? std::string("{}") : output.substr(brace), nullptr, false);
  return true;
}

/// Per topic (received, lost upstream) from the summary `alma bag record` prints at the end.
std::map<std::string, std::pair<uint64_t, uint64_t>> RecorderSummary(const std::string& log) {
  std::map<std::string, std::pair<uint64_t, uint64_t>> out;
  std::istringstream in(log);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("  /", 0) != 0) continue;
    const size_t space = line.find(' ', 2), colon = line.find("): ");
    if (space == std::string::npos || colon == std::string::npos) continue;
    uint64_t lost = 0;
    if (const size_t r = line.find("DDS reported "); r != std::string::npos) lost = std::stoull(line.substr(r + 13));
    out[line.substr(2, space - 2)] = {std::stoull(line.substr(colon + 3)), lost};
  }
  return out;
}

TEST(RecorderDds, NothingLostAtTheStackRates) {
  testkit::ShmGuard shm;
  Participant p("stack", testkit::IsolatedTransport());
  const std::string path = TempPath("rates.mcap");
  testkit::ChildProcess recorder(RecordArgs(path), TempPath("rates.log"));
  SyntheticStack stack(p);
  ASSERT_TRUE(testkit::WaitUntil([&] { return stack.Matched(); })) << ReadText(TempPath("rates.log"));
  std::this_thread::sleep_for(std::chrono::seconds(1));  // the readers' side of the matching
  stack.Run(4.0);
  std::this_thread::sleep_for(std::chrono::seconds(1));  // repairs of the last samples on a loaded machine
  recorder.Signal(SIGINT);
  ASSERT_EQ(recorder.Wait(), 0) << ReadText(TempPath("rates.log"));

  const BagSummary s = Summarize(path);
  EXPECT_TRUE(s.scan.complete && s.scan.error.empty()) << s.scan.error;
  ASSERT_EQ(s.topics.size(), SyntheticStack::Topics().size());
  const auto received = RecorderSummary(ReadText(TempPath("rates.log")));
  uint64_t total = 0;
  for (const auto& t : s.topics) {
    SCOPED_TRACE(t.topic);
    ASSERT_TRUE(received.count(t.topic)) << ReadText(TempPath("rates.log"));
    const auto [got, upstream_lost] = received.at(t.topic);
    // Zero loss at the stack's rates, every QoS alike: the writers refused nothing, DDS lost nothing upstream
    // (reliable writers keep a repair window, docs/bag.md), the recorder received and wrote every sample sent.
    EXPECT_EQ(stack.refused.at(t.topic), 0u);
    EXPECT_EQ(upstream_lost, 0u);
    EXPECT_EQ(got, stack.sent.at(t.topic));
    EXPECT_EQ(t.count, stack.sent.at(t.topic));
    EXPECT_EQ(t.sequence_gaps, 0u);
    EXPECT_EQ(t.schema_encoding, "omgidl");
    EXPECT_EQ(t.message_encoding, "cdr");
    EXPECT_EQ(t.type.rfind("alma::msg::", 0), 0u);
    total += t.count;
  }
  EXPECT_GT(stack.sent.at("/alma/imu"), 3900u);
  for (const auto& t : s.topics) {
    if (t.topic == "/alma/imu") {
      EXPECT_EQ(t.metadata.at("reliability"), "best_effort");
    } else if (t.topic == "/alma/robot_state") {
      EXPECT_EQ(t.metadata.at("reliability"), "reliable");
    } else if (t.topic == "/alma/mpc_plan") {
      EXPECT_EQ(t.metadata.at("durability"), "transient_local");
    }
  }
  std::printf("recorded %llu messages in %.2f s, %llu bytes\n", static_cast<unsigned long long>(total),
              1e-9 * static_cast<double>(s.end_ns - s.start_ns), static_cast<unsigned long long>(s.file_bytes));
  std::remove(path.c_str());
}

TEST(RecorderDds, KillNineThenRecoverKeepsEverythingBeforeTheLastFlush) {
  testkit::ShmGuard shm;
  Participant p("stack", testkit::IsolatedTransport());
  const std::string path = TempPath("killed.mcap"), fixed = TempPath("recovered.mcap");
  testkit::ChildProcess recorder(RecordArgs(path, {"--flush-interval", "100"}), TempPath("killed.log"));
  SyntheticStack stack(p);
  ASSERT_TRUE(testkit::WaitUntil([&] { return stack.Matched(); }));
  std::this_thread::sleep_for(std::chrono::seconds(1));
  std::map<std::string, uint64_t> safe;  // sent at least 5 flush intervals before the kill
  stack.Run(2.5, [&](uint64_t k) {
    if (k == 1500) safe = stack.sent;
    if (k == 2000) recorder.Signal(SIGKILL);
  });
  EXPECT_EQ(recorder.Wait(), 128 + SIGKILL);

  std::string out;
  EXPECT_EQ(testkit::RunCommand({testkit::AlmaExecutable(), "bag", "info", path}, &out), 2) << out;
  EXPECT_NE(out.find("INCOMPLETE"), std::string::npos) << out;
  EXPECT_NE(out.find("alma bag recover"), std::string::npos) << out;
  ASSERT_EQ(testkit::RunCommand({testkit::AlmaExecutable(), "bag", "recover", path, "-o", fixed}, &out), 0) << out;

  const BagSummary s = Summarize(fixed);
  EXPECT_TRUE(s.scan.complete && s.scan.error.empty() && s.scan.indexes_ok) << s.scan.error;
  size_t fast_topics = 0;
  for (const auto& t : s.topics) {
    SCOPED_TRACE(t.topic);
    // Every message sent 5 flush intervals before the kill is there, none missing in between (every QoS).
    EXPECT_GE(t.count, safe.at(t.topic));
    EXPECT_EQ(t.sequence_gaps, 0u);
    fast_topics += safe.at(t.topic) >= 1500 ? 1 : 0;
  }
  EXPECT_EQ(fast_topics, 4u);
  EXPECT_EQ(testkit::RunCommand({testkit::AlmaExecutable(), "bag", "info", fixed}, &out), 0) << out;
  nlohmann::json v;
  if (NodeValidate(fixed, v)) {
    for (const auto& [topic, n] : safe) {
      SCOPED_TRACE(topic);
      ASSERT_TRUE(v["topics"].contains(topic)) << v.dump();
      EXPECT_EQ(v["topics"][topic]["seq_unique"], v["topics"][topic]["count"]);
      if (topic == "/alma/imu" || topic == "/alma/joint_state" || topic == "/alma/joint_command") {
        EXPECT_EQ(v["topics"][topic]["seq_first"], 0);
        EXPECT_GE(v["topics"][topic]["seq_unique"].get<uint64_t>(), n);
      }
      EXPECT_EQ(v["topics"][topic]["decoded"], v["topics"][topic]["count"]);
    }
  } else {
    std::printf("note: tests/bag/node_modules absent: recovered file not checked with the Foxglove readers\n");
  }
  std::remove(path.c_str());
  std::remove(fixed.c_str());
}

TEST(RecorderDds, PlayExportAndPlot) {
  testkit::ShmGuard shm;
  Participant p("stack", testkit::IsolatedTransport());
  const std::string path = TempPath("play.mcap");
  {
    RecorderOptions options;
    options.path = path;
    options.topics = SyntheticStack::Topics();
    Recorder recorder(options);
    SyntheticStack stack(p);
    ASSERT_TRUE(testkit::WaitUntil([&] { return stack.Matched(); }));
    std::this_thread::sleep_for(std::chrono::seconds(1));
    stack.Run(1.0);
    ASSERT_TRUE(testkit::WaitUntil([&] {
      uint64_t n = 0, sent = 0;
      for (const auto& st : recorder.Stats()) n += st.received;
      for (const auto& [t, c] : stack.sent) sent += c;
      return n == sent;
    }));
    recorder.Stop();
  }
  const BagSummary s = Summarize(path);
  ASSERT_TRUE(s.scan.complete && s.scan.error.empty()) << s.scan.error;
  uint64_t recorded_rs = 0, recorded_obj = 0;
  for (const auto& t : s.topics) {
    if (t.topic == "/alma/robot_state") recorded_rs = t.count;
    if (t.topic == "/alma/object_state") recorded_obj = t.count;
  }
  ASSERT_GT(recorded_rs, 900u);

  // Play two topics at twice the speed into subscriptions of this process.
  std::vector<uint64_t> seqs;
  std::mutex mutex;
  Subscription<msg::RobotState> rs(p, "/alma/robot_state", QosProfile::kState, [&](const msg::RobotState& m) {
    std::lock_guard<std::mutex> lock(mutex);
    seqs.push_back(m.header().seq());
  });
  Subscription<msg::ObjectState> obj(p, "/alma/object_state", QosProfile::kState);
  Subscription<msg::Imu> imu(p, "/alma/imu", QosProfile::kSensor);
  std::string out;
  ASSERT_EQ(testkit::RunCommand({testkit::AlmaExecutable(), "bag", "play", path, "--rate", "2", "--topics",
                                 "/alma/robot_state", "/alma/object_state"},
                                &out),
            0)
      << out;
  EXPECT_TRUE(testkit::WaitUntil([&] { return rs.Count() == recorded_rs; })) << rs.Count() << " of " << recorded_rs;
  EXPECT_EQ(obj.Count(), recorded_obj);
  EXPECT_EQ(imu.Count(), 0u);  // filtered out
  {
    std::lock_guard<std::mutex> lock(mutex);
    for (size_t i = 1; i < seqs.size(); ++i) ASSERT_EQ(seqs[i], seqs[i - 1] + 1) << "order at " << i;
  }

  // Export: fields as columns, one row per message.
  const std::string csv = TempPath("obj.csv");
  ASSERT_EQ(testkit::RunCommand({testkit::AlmaExecutable(), "bag", "export", path, "--topic", "/alma/object_state",
                                 "--csv", "-o", csv},
                                &out),
            0)
      << out;
  std::ifstream in(csv);
  std::string header, line;
  std::getline(in, header);
  size_t rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, recorded_obj);
  EXPECT_EQ(header.rfind("log_time_ns,publish_time_ns,sequence,", 0), 0u) << header;
  EXPECT_NE(header.find("objects[0].q[0]"), std::string::npos);
  EXPECT_NE(header.find("header.stamp_ns"), std::string::npos);

  // Plot (matplotlib from python3-matplotlib).
  const std::string png = TempPath("plot.png");
  if (testkit::RunCommand({"/usr/bin/python3", "-c", "import matplotlib"}) == 0) {
    ASSERT_EQ(testkit::RunCommand({testkit::AlmaExecutable(), "bag", "plot", path, "/alma/object_state:objects[0].q[0]",
                                   "/alma/robot_state:base_position[2]", "-o", png, "--title", "door"},
                                  &out, std::chrono::seconds(120)),
              0)
        << out;
    std::ifstream f(png, std::ios::binary);
    char magic[8] = {};
    f.read(magic, 8);
    EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  } else {
    std::printf("note: /usr/bin/python3 has no matplotlib: plot not checked\n");
  }
  EXPECT_EQ(testkit::RunCommand({testkit::AlmaExecutable(), "bag", "plot", path, "/alma/object_state:no_such_field",
                                 "-o", png},
                                &out),
            1);
  EXPECT_NE(out.find("no field 'no_such_field'"), std::string::npos) << out;
  std::remove(csv.c_str());
  std::remove(png.c_str());
  std::remove(path.c_str());
}

TEST(RecorderDds, BadInputGivesClearErrors) {
  testkit::ShmGuard shm;
  testkit::IsolatedTransport();
  const std::string alma = testkit::AlmaExecutable();
  std::string out;
  auto run = [&](const std::vector<std::string>& args) {
    out.clear();
    const int rc = testkit::RunCommand(args, &out);
    EXPECT_LT(rc, 128) << "killed by a signal: " << out;  // never a crash
    return rc;
  };
  // A valid file to damage.
  const std::string good = TempPath("good.mcap");
  {
    mcap::Writer w;
    w.Open(good, {});
    const uint16_t c = w.AddChannel(0, "/x", "cdr", {});
    std::vector<uint8_t> payload(64, 1);
    for (uint32_t i = 0; i < 500; ++i) {
      w.Write({c, i, 1000 + i, 1000 + i, payload.data(), payload.size()});
      if (i % 100 == 99) w.Flush();
    }
    w.Close();
  }
  std::ifstream in(good, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());

  EXPECT_EQ(run({alma, "bag", "info", "/nonexistent_alma_dir/a.mcap"}), 1);
  EXPECT_NE(out.find("/nonexistent_alma_dir/a.mcap"), std::string::npos) << out;

  const std::string garbage = TempPath("garbage.mcap");
  std::ofstream(garbage) << "definitely not MCAP";
  EXPECT_EQ(run({alma, "bag", "info", garbage}), 1);
  EXPECT_NE(out.find("not an MCAP file"), std::string::npos) << out;
  EXPECT_EQ(run({alma, "bag", "recover", garbage}), 1);
  EXPECT_NE(out.find("cannot recover"), std::string::npos) << out;

  const std::string cut = TempPath("cut.mcap");
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  EXPECT_EQ(run({alma, "bag", "info", cut}), 2);
  EXPECT_NE(out.find("INCOMPLETE"), std::string::npos) << out;

  const std::string flipped = TempPath("flipped.mcap");
  std::string damaged = bytes;
  damaged[damaged.size() / 4] ^= 0x5A;
  std::ofstream(flipped, std::ios::binary) << damaged;
  EXPECT_EQ(run({alma, "bag", "info", flipped}), 2);
  EXPECT_TRUE(out.find("CRC") != std::string::npos || out.find("damaged") != std::string::npos ||
              out.find("malformed") != std::string::npos) << out;

  EXPECT_EQ(run({alma, "bag", "export", good, "--topic", "/alma/unknown", "--csv"}), 1);
  EXPECT_NE(out.find("topic '/alma/unknown' is not in"), std::string::npos) << out;
  EXPECT_EQ(run({alma, "bag", "export", good, "--topic", "/x", "--csv"}), 1);  // no schema: no decoder
  EXPECT_NE(out.find("no decoder"), std::string::npos) << out;
  EXPECT_EQ(run({alma, "bag", "play", good, "--topics", "/alma/unknown"}), 1);
  EXPECT_NE(out.find("'/alma/unknown' is not in"), std::string::npos) << out;

  EXPECT_EQ(run({alma, "bag", "record", "-o", "/nonexistent_alma_dir/r.mcap", "/alma/imu"}), 1);
  EXPECT_NE(out.find("cannot create '/nonexistent_alma_dir/r.mcap'"), std::string::npos) << out;
  EXPECT_EQ(run({alma, "bag", "record", "-o", TempPath("x.mcap"), "bad topic"}), 2);
  EXPECT_NE(out.find("invalid topic name"), std::string::npos) << out;
  EXPECT_EQ(run({alma, "bag", "record", "-o", TempPath("x.mcap")}), 2);
  const std::string unknown = TempPath("unknown.mcap");
  EXPECT_EQ(run({alma, "bag", "record", "-o", unknown, "/alma/nobody_publishes_this", "--duration", "1.5"}), 3);
  EXPECT_NE(out.find("no writer was ever discovered for '/alma/nobody_publishes_this'"), std::string::npos) << out;
  EXPECT_EQ(run({alma, "bag", "info", unknown}), 0) << out;  // still a valid (empty) file
  for (const auto& f : {good, garbage, cut, flipped, unknown, TempPath("x.mcap")}) std::remove(f.c_str());
}

}  // namespace
}  // namespace alma::recorder
