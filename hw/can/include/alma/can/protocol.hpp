#pragma once
// ALMA C actuator protocol on classic CAN (docs/can-protocol.md), as pure functions: no I/O, no allocation,
// no exception. Frames are Linux `struct can_frame` (<linux/can.h>), the bytes SocketCAN and the user-space bus
// carry. Identifiers (11 bit): function code << 7 | node id (1..127), CANopen style:
//   0x180 + node   STATUS    actuator -> master, 7 bytes: q 16 bit, qd 12, tau 12, temperature, 6 fault bits, state
//   0x200 + node   COMMAND   master -> actuator, 8 bytes: impedance (q*, qd*, kp, kd, tau_ff), MIT Mini Cheetah layout
//   0x600 + node   CONTROL   master -> actuator, 1 byte opcode (enable, disable, set zero, clear faults, query)
// Every COMMAND and CONTROL frame is answered by one STATUS frame.
#include <linux/can.h>

#include <cstdint>

namespace alma::can {

inline constexpr std::uint32_t kStatusBase = 0x180;
inline constexpr std::uint32_t kCommandBase = 0x200;
inline constexpr std::uint32_t kControlBase = 0x600;
inline constexpr int kMaxNodeId = 127;

/// Fixed-point ranges of one actuator (from config/hw/*.yaml). Position [q_min, q_max]; the others symmetric
/// (+-) or from 0 (gains).
struct Scaling {
  double q_min = -12.5, q_max = 12.5;  ///< rad (16 bit)
  double qd_max = 45.0;                ///< rad/s (12 bit, [-qd_max, qd_max])
  double kp_max = 500.0;               ///< N m / rad (12 bit, [0, kp_max])
  double kd_max = 5.0;                 ///< N m s / rad (12 bit, [0, kd_max])
  double tau_max = 18.0;               ///< N m (12 bit, [-tau_max, tau_max])
  /// True when every range is finite and non-empty (q_min < q_max, maxima > 0).
  bool Valid() const;
};

struct ImpedanceCommand {
  double q = 0, qd = 0, kp = 0, kd = 0, tau = 0;  ///< tau = tau + kp (q - q_meas) + kd (qd - qd_meas)
};

/// Actuator state (2 bits of the status frame).
enum class ActuatorState : std::uint8_t { kDisabled = 0, kEnabled = 1, kFault = 2 };

/// Fault bits of the status frame (6 bits, byte 6 bits 7..2).
enum ActuatorFault : std::uint8_t {
  kFaultOverTemperature = 1u << 0,
  kFaultOverCurrent = 1u << 1,
  kFaultVoltage = 1u << 2,
  kFaultEncoder = 1u << 3,         ///< encoder or internal (driver stage) fault
  kFaultCommandTimeout = 1u << 4,  ///< no COMMAND within the actuator's watchdog time: damping (not latched)
  kFaultBadFrame = 1u << 5,        ///< a frame addressed to it had a wrong length or opcode (not latched)
};
inline constexpr std::uint8_t kAllFaults = 0x3F;
/// Fault bits that latch the FAULT state (cleared only by CONTROL clear-faults once the cause is gone).
inline constexpr std::uint8_t kLatchingFaults = kFaultOverTemperature | kFaultOverCurrent | kFaultVoltage | kFaultEncoder;

struct Status {
  double q = 0, qd = 0, tau = 0;  ///< rad, rad/s, N m (measured)
  int temperature_c = 0;          ///< -40 .. 215 degC
  std::uint8_t faults = 0;        ///< ActuatorFault bits (6)
  ActuatorState state = ActuatorState::kDisabled;
};

enum class ControlOp : std::uint8_t { kEnable = 0x01, kDisable = 0x02, kSetZero = 0x03, kClearFaults = 0x04, kQuery = 0x05 };

enum class CodecStatus : std::uint8_t {
  kOk = 0,
  kNonFinite,      ///< a NaN or infinite value
  kOutOfRange,     ///< a value outside its scaling range (never clamped silently)
  kBadNode,        ///< node id outside 1..127
  kWrongId,        ///< the frame's id is not of this kind (or has EFF/RTR/ERR flags)
  kWrongLength,    ///< DLC differs from the layout
  kBadValue,       ///< a field holds an undefined value (state 3, fault bits above 6, unknown opcode)
};
const char* ToString(CodecStatus s);

// Fixed point (MIT convention with rounding): u = round((x - lo) / (hi - lo) * (2^bits - 1)).
std::uint32_t FloatToUint(double x, double lo, double hi, int bits);
double UintToFloat(std::uint32_t u, double lo, double hi, int bits);

/// Frame kinds by identifier (no payload check).
enum class FrameKind : std::uint8_t { kUnknown, kStatus, kCommand, kControl, kError };
FrameKind Classify(const can_frame& f, int* node = nullptr);

// Encoders: a value outside its range or non-finite is an error (the frame is not written).
CodecStatus EncodeCommand(int node, const Scaling& s, const ImpedanceCommand& c, can_frame& out);
CodecStatus EncodeStatus(int node, const Scaling& s, const Status& st, can_frame& out);
CodecStatus EncodeControl(int node, ControlOp op, can_frame& out);

// Decoders: check identifier kind, flags, DLC and field values; on success `node` is the sender/addressee.
CodecStatus DecodeCommand(const can_frame& f, const Scaling& s, int& node, ImpedanceCommand& out);
CodecStatus DecodeStatus(const can_frame& f, const Scaling& s, int& node, Status& out);
CodecStatus DecodeControl(const can_frame& f, int& node, ControlOp& out);

/// Quantisation step of each field (half of it is the worst-case round-trip error).
struct Resolution {
  double q, qd, kp, kd, tau;
};
Resolution ResolutionOf(const Scaling& s);

}  // namespace alma::can
