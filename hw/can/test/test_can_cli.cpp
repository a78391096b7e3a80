// `alma can dump` / `alma can send` on the user-space bus (the same commands work on socketcan:<if>).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <thread>

#include "alma/runtime/testing.hpp"

namespace {

namespace tk = alma::runtime::testkit;

TEST(CanCli, DumpSeesWhatSendSends) {
  const std::string alma = tk::AlmaExecutable();
  const std::string prefix = "cli" + std::to_string(::getpid()) + "/";
  const std::string out = std::string(ALMA_BINARY_DIR) + "/test_can_cli_" + std::to_string(::getpid()) + ".txt";
  tk::ChildProcess dump({alma, "can", "dump", "user:cli", "--decode", "-n", "2", "--prefix", prefix, "--duration", "20"}, out);
  // Send until dump (which may still be starting) has printed both frames.
  auto contents = [&] {
    std::ifstream f(out);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  };
  ASSERT_TRUE(tk::WaitUntil([&] {
    tk::RunCommand({alma, "can", "send", "user:cli", "201#8000800000000800", "--prefix", prefix});
    tk::RunCommand({alma, "can", "send", "cli", "605#01", "--prefix", prefix});
    return !dump.Running();
  }, std::chrono::seconds(30), std::chrono::milliseconds(200)));
  const std::string text = contents();
  EXPECT_NE(text.find("201   [8]  80 00 80 00 00 00 08 00   COMMAND node 1"), std::string::npos) << text;
  // A malformed frame is a clear error (exit code 2).
  std::string err;
  EXPECT_EQ(tk::RunCommand({alma, "can", "send", "user:cli", "12G#00", "--prefix", prefix}, &err), 2);
  EXPECT_NE(err.find("hexadecimal"), std::string::npos) << err;
  std::remove(out.c_str());
}

// The bench's JSON contract: {"buses": [{"name", "load"}], "cycle_us": {"median", "max"}}, every load below 0.8.
TEST(CanCli, BenchJson) {
  std::string out;
  ASSERT_EQ(tk::RunCommand({tk::AlmaExecutable(), "bench", "can", "--json", "--cycles", "300"}, &out,
                           std::chrono::minutes(2)), 0) << out;
  const auto j = nlohmann::json::parse(out.substr(out.find('{')));
  ASSERT_EQ(j.size(), 2u) << out;
  ASSERT_EQ(j["buses"].size(), 6u);
  for (const auto& b : j["buses"]) {
    EXPECT_EQ(b.size(), 2u);
    EXPECT_TRUE(b["name"].is_string());
    EXPECT_GT(b["load"].get<double>(), 0.0);
    EXPECT_LT(b["load"].get<double>(), 0.8) << b["name"];
  }
  ASSERT_EQ(j["cycle_us"].size(), 2u);
  EXPECT_GT(j["cycle_us"]["median"].get<double>(), 0.0);
  EXPECT_GE(j["cycle_us"]["max"].get<double>(), j["cycle_us"]["median"].get<double>());
}

// The CAN launch files stay valid (structure, types, every component's parameters).
TEST(CanCli, LaunchFilesCheck) {
  for (const char* f : {"config/launch/sim_can.yaml", "config/launch/closed_loop_door_can.yaml"}) {
    std::string out;
    EXPECT_EQ(tk::RunCommand({tk::AlmaExecutable(), "launch", std::string(ALMA_SOURCE_DIR) + "/" + f, "--check"}, &out), 0)
        << f << ": " << out;
  }
}

}  // namespace
