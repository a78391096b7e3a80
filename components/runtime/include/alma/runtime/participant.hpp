#pragma once
// DDS participant with the project's transport defaults (GUIDE section 5): shared memory plus UDPv4 restricted
// to 127.0.0.1, unicast-only discovery on 127.0.0.1, nothing on any other interface. Multi-host operation is opt-in
// by naming interfaces (TransportConfig::interfaces). One participant per process; composed components share it.
#include "alma/runtime/qos.hpp"
#include "alma/runtime/security.hpp"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace alma::runtime {

struct TransportConfig {
  int domain_id = 0;                    ///< DDS domain; ALMA_DOMAIN_ID in the environment overrides the default 0
  bool shared_memory = true;            ///< SHM transport (same-host traffic without the network stack)
  /// Extra interfaces for multi-host use (names like "eth0" or IPv4 addresses). Empty: loopback only.
  std::vector<std::string> interfaces;
  /// Unicast discovery peers for multi-host use (IPv4 addresses); 127.0.0.1 is always a peer.
  std::vector<std::string> peers;
  /// Highest participant index probed on each peer (participants per host that can find each other).
  uint32_t max_participants_per_host = 32;
  uint32_t shm_segment_bytes = 2u * 1024u * 1024u;  ///< per-participant SHM segment (MpcPlan fits unfragmented)
  /// Fast DDS Discovery Server(s) for networks without multicast: "IP:port[;IP:port...]" (server i has the GUID
  /// prefix of `fastdds discovery -i i`). Empty: unicast discovery through `peers`. docs/deploy.md "Multi-host".
  std::string discovery_server;
  /// Opt-in DDS Security (authentication, access control, encryption); off by default. docs/security.md.
  SecurityConfig security;
};

/// Default transport: domain from ALMA_DOMAIN_ID (if set), loopback + SHM; security from ALMA_SECURITY_DIR and
/// ALMA_SECURITY_IDENTITY (if set).
TransportConfig DefaultTransportConfig();

namespace detail {
struct ParticipantImpl;
}

class Participant {
 public:
  /// Creates the DDS participant; throws std::runtime_error when Fast DDS refuses.
  explicit Participant(const std::string& name, const TransportConfig& config = DefaultTransportConfig());
  ~Participant();  ///< deletes every contained DDS entity, then the participant
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  const std::string& Name() const;
  int DomainId() const;
  /// Locators configured in this participant's QoS (explicit lists only; Fast DDS fills the rest from the
  /// transports). What a participant really announces is seen by another one: DiscoveredParticipantInfo().
  std::vector<std::string> ConfiguredLocators() const;
  /// Waits until every sample written so far by this participant's asynchronous writers (QosProfile::kPlan) is
  /// acknowledged by their matched reliable readers, at most timeout_s per writer. An asynchronous write returns
  /// before Fast DDS's publishing thread delivered it, even to a reader in the same process; a lockstep host calls
  /// this after each step so that the next component sees the sample (ComponentHost, docs/runtime.md).
  /// True when all were acknowledged in time.
  bool WaitForAsyncDeliveries(double timeout_s);

  detail::ParticipantImpl& Impl() { return *impl_; }

 private:
  std::unique_ptr<detail::ParticipantImpl> impl_;
};

}  // namespace alma::runtime
