#pragma once
// What the participant discovered: topics with their types and endpoint counts (`alma topic list`).
#include "alma/runtime/participant.hpp"

#include <string>
#include <vector>

namespace alma::runtime {

struct TopicInfo {
  std::string name;
  std::string type;
  size_t publishers = 0;
  size_t subscribers = 0;
};

/// Remote endpoints discovered so far by `participant`, grouped by topic (sorted by name).
std::vector<TopicInfo> DiscoveredTopics(Participant& participant);
/// A remote participant and every locator it announced (metatraffic and default, unicast and multicast),
/// formatted "UDPv4:127.0.0.1:7410", "SHM:0.0.0.0:7411", "UDPv4:239.255.0.1:7400".
struct ParticipantInfo {
  std::string name;
  std::vector<std::string> locators;
};

/// Remote participants discovered so far (alive).
std::vector<ParticipantInfo> DiscoveredParticipantInfo(Participant& participant);

}  // namespace alma::runtime
