// Multi-host option "Discovery Server" (TransportConfig::discovery_server): two client participants that cannot
// find each other without a server (no peers are probed) discover each other through a Fast DDS discovery server
// on loopback, and exchange data. Skips when fast-discovery-server (fastdds-tools) is not installed.
#include "alma/runtime/messages.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/subscription.hpp"
#include "alma/runtime/testing.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <thread>

using namespace alma::runtime;

namespace {

const char* kServer = "/usr/bin/fast-discovery-server";

TEST(DiscoveryServerTest, ClientsDiscoverEachOtherThroughTheServerOnly) {
  if (!std::filesystem::exists(kServer)) GTEST_SKIP() << kServer << " missing (Debian package fastdds-tools)";
  testkit::ShmGuard shm;
  const int port = 21000 + static_cast<int>(getpid() % 20000);
  TransportConfig t = testkit::IsolatedTransport();
  t.discovery_server = "127.0.0.1:" + std::to_string(port);
  Participant a("ds_client_a", t);
  Participant b("ds_client_b", t);
  Publisher<alma::msg::JointState> pub(a, "/alma/ds_test", QosProfile::kSensor);
  Subscription<alma::msg::JointState> sub(b, "/alma/ds_test", QosProfile::kSensor);
  std::atomic<bool> stop{false};
  std::thread pump([&] {
    alma::msg::JointState js{};
    while (!stop) {
      pub.Publish(js);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  // Without the server: clients do not probe peers, so nothing matches.
  std::this_thread::sleep_for(std::chrono::seconds(2));
  EXPECT_EQ(pub.MatchedSubscriptions(), 0u);
  EXPECT_EQ(sub.Count(), 0u);
  {
    testkit::ChildProcess server({kServer, "-i", "0", "-l", "127.0.0.1", "-p", std::to_string(port)});
    EXPECT_TRUE(testkit::WaitUntil([&] { return sub.Count() >= 10; })) << "samples through the server: " << sub.Count();
    EXPECT_EQ(pub.MatchedSubscriptions(), 1u);
  }
  stop = true;
  pump.join();
}

TEST(DiscoveryServerTest, BadServerListIsAClearError) {
  TransportConfig t = testkit::IsolatedTransport();
  t.discovery_server = "not-an-address";
  try {
    Participant p("ds_bad", t);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("transport.discovery_server"), std::string::npos) << e.what();
  }
}

}  // namespace
