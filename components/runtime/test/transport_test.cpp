// The transport default: a runtime participant announces only loopback (127.0.0.1) and shared-memory locators.
#include "alma/runtime/graph.hpp"
#include "alma/runtime/participant.hpp"
#include "alma/runtime/testing.hpp"

#include <gtest/gtest.h>

#include <string>

using namespace alma::runtime;

namespace {

bool LoopbackOrShm(const std::string& locator) {
  return locator.rfind("UDPv4:127.0.0.1:", 0) == 0 || locator.rfind("SHM:", 0) == 0;
}

// Waits until `observer` discovered a participant called `name`; returns its announced locators.
std::vector<std::string> AnnouncedLocators(Participant& observer, const std::string& name) {
  std::vector<std::string> locators;
  const bool found = testkit::WaitUntil([&] {
    for (const auto& p : DiscoveredParticipantInfo(observer)) {
      if (p.name == name) {
        locators = p.locators;
        return true;
      }
    }
    return false;
  });
  EXPECT_TRUE(found) << "participant " << name << " not discovered";
  return locators;
}

}  // namespace

TEST(Transport, RuntimeParticipantAnnouncesOnlyLoopbackAndShm) {
  testkit::ShmGuard shm;
  Participant observer("observer", testkit::IsolatedTransport());
  Participant subject("subject", testkit::IsolatedTransport());
  const auto locators = AnnouncedLocators(observer, "subject");
  ASSERT_FALSE(locators.empty());
  bool has_udp_loopback = false, has_shm = false;
  for (const auto& l : locators) {
    EXPECT_TRUE(LoopbackOrShm(l)) << "non-loopback locator announced: " << l;
    has_udp_loopback = has_udp_loopback || l.rfind("UDPv4:127.0.0.1:", 0) == 0;
    has_shm = has_shm || l.rfind("SHM:", 0) == 0;
  }
  EXPECT_TRUE(has_udp_loopback);
  EXPECT_TRUE(has_shm);
  for (const auto& l : subject.ConfiguredLocators()) EXPECT_TRUE(LoopbackOrShm(l)) << l;
}

TEST(Transport, WithoutShmOnlyLoopbackUdp) {
  TransportConfig config = testkit::IsolatedTransport();
  config.shared_memory = false;
  Participant observer("observer", testkit::IsolatedTransport());
  Participant subject("udp_only", config);
  const auto locators = AnnouncedLocators(observer, "udp_only");
  ASSERT_FALSE(locators.empty());
  for (const auto& l : locators) EXPECT_EQ(l.rfind("UDPv4:127.0.0.1:", 0), 0u) << l;
}

TEST(Transport, DomainFromEnvironmentIsValidated) {
  setenv("ALMA_DOMAIN_ID", "999", 1);
  EXPECT_THROW(DefaultTransportConfig(), std::invalid_argument);
  setenv("ALMA_DOMAIN_ID", "12", 1);
  EXPECT_EQ(DefaultTransportConfig().domain_id, 12);
  unsetenv("ALMA_DOMAIN_ID");
}
