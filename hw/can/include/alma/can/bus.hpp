#pragma once
// A CAN bus endpoint: send and receive Linux `struct can_frame`s. Two backends:
//   socketcan:<ifname>   raw SocketCAN socket (PF_CAN; filters, error frames, bus-off), socketcan_bus.cpp
//   user:<channel>       user-space bus: every process that opens the same channel sees every frame the others
//                        send (a mesh of Unix-domain SOCK_SEQPACKET sockets, abstract namespace), user_bus.cpp
// Send/Receive are real-time safe (no allocation) and thread safe (one sender and one receiver thread at a time,
// or several senders).
#include <linux/can.h>
#include <linux/can/error.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace alma::can {

enum class BusResult : std::uint8_t {
  kOk = 0,
  kTimeout,  ///< Receive: nothing within the timeout
  kBusOff,   ///< the controller is bus-off: nothing sent
  kError,    ///< an I/O error (see errno)
};

/// Acceptance filter, SocketCAN semantics: a frame passes when (frame.id & mask) == (id & mask).
struct Filter {
  std::uint32_t id = 0, mask = 0;
};

struct BusCounters {
  std::uint64_t tx = 0, rx = 0, tx_dropped = 0, rx_errors = 0, bus_off = 0;
};

class Bus {
 public:
  virtual ~Bus() = default;
  const std::string& Name() const { return name_; }
  /// Sends one frame to every other endpoint (never to itself).
  virtual BusResult Send(const can_frame& frame) = 0;
  /// Waits up to timeout_us (0: poll, < 0: forever) for a frame. Error frames (CAN_ERR_FLAG) are delivered when
  /// error reporting is on (default); bus-off arrives as an error frame with CAN_ERR_BUSOFF.
  virtual BusResult Receive(can_frame& frame, std::int64_t timeout_us) = 0;
  /// Replaces the acceptance filters (empty: accept everything). Not real-time (call at configuration).
  virtual void SetFilters(const std::vector<Filter>& filters) = 0;
  virtual void SetErrorReporting(bool on) = 0;
  virtual BusCounters Counters() const = 0;
  /// A file descriptor that becomes readable when Receive has something (poll()).
  virtual int Fd() const = 0;

 protected:
  std::string name_;
};

/// Opens "socketcan:<ifname>" or "user:<channel>" (a bare name means user:<name>). `user_prefix` is prepended to
/// user channels (keeps test runs apart); empty: DefaultUserPrefix(). Throws std::runtime_error naming the bus and
/// the reason.
std::unique_ptr<Bus> OpenBus(const std::string& spec, const std::string& user_prefix = "");
/// $ALMA_CAN_PREFIX, else "domain<ALMA_DOMAIN_ID>/" when ALMA_DOMAIN_ID is set (so every process of one isolated
/// DDS domain shares its buses and no other), else "".
std::string DefaultUserPrefix();

/// True when this kernel has PF_CAN sockets (false here and in CI: EAFNOSUPPORT).
bool SocketCanAvailable(std::string* why = nullptr);

/// "123#DEADBEEF" (cansend syntax; "12345678#.." extended, "123#R" remote) <-> can_frame. Parse returns false on
/// malformed text and fills `why`.
bool ParseFrame(const std::string& text, can_frame& out, std::string* why = nullptr);
std::string FormatFrame(const can_frame& f);  ///< candump style: "123   [8]  01 02 03 04 05 06 07 08"

/// User-space bus fault injection (tests, `alma can send --bus-off`): every endpoint of the channel goes bus-off
/// for `duration_ms` (an error frame CAN_ERR_BUSOFF, then sends fail; afterwards CAN_ERR_RESTARTED).
bool InjectUserBusOff(const std::string& channel, int duration_ms, const std::string& user_prefix = "");

/// Line-corruption injection on a user-space endpoint: every n-th frame this endpoint sends (n > 0; 0 = off) has
/// one bit flipped after its CRC was computed, so receivers see a CRC error (an error frame), as on a real bus.
void SetUserBusCorruptEvery(Bus& bus, int n);

}  // namespace alma::can
