#include "alma/can/protocol.hpp"

#include <cmath>
#include <cstring>

namespace alma::can {

bool Scaling::Valid() const {
  return std::isfinite(q_min) && std::isfinite(q_max) && q_min < q_max && std::isfinite(qd_max) && qd_max > 0 &&
         std::isfinite(kp_max) && kp_max > 0 && std::isfinite(kd_max) && kd_max > 0 && std::isfinite(tau_max) &&
         tau_max > 0;
}

const char* ToString(CodecStatus s) {
  switch (s) {
    case CodecStatus::kOk: return "ok";
    case CodecStatus::kNonFinite: return "non-finite value";
    case CodecStatus::kOutOfRange: return "value out of range";
    case CodecStatus::kBadNode: return "node id outside 1..127";
    case CodecStatus::kWrongId: return "wrong identifier";
    case CodecStatus::kWrongLength: return "wrong length";
    case CodecStatus::kBadValue: return "undefined field value";
  }
  return "?";
}

std::uint32_t FloatToUint(double x, double lo, double hi, int bits) {
  const double max_u = static_cast<double>((1u << bits) - 1u);
  double u = std::round((x - lo) / (hi - lo) * max_u);
  if (!(u >= 0.0)) u = 0.0;  // also NaN
  if (u > max_u) u = max_u;
  return static_cast<std::uint32_t>(u);
}

double UintToFloat(std::uint32_t u, double lo, double hi, int bits) {
  const std::uint32_t max_code = (1u << bits) - 1u;
  if (u >= max_code) return hi;  // exactly the range end (no rounding above it)
  return lo + static_cast<double>(u) * (hi - lo) / static_cast<double>(max_code);
}

namespace {

bool In(double x, double lo, double hi) { return x >= lo && x <= hi; }
bool Finite5(double a, double b, double c, double d, double e) {
  return std::isfinite(a) && std::isfinite(b) && std::isfinite(c) && std::isfinite(d) && std::isfinite(e);
}
bool NodeOk(int node) { return node >= 1 && node <= kMaxNodeId; }
void Header(can_frame& f, std::uint32_t id, std::uint8_t dlc) {
  std::memset(&f, 0, sizeof f);
  f.can_id = id;
  f.can_dlc = dlc;
}
// Standard data frame with id in [base + 1, base + 127]?
bool IdOf(const can_frame& f, std::uint32_t base, int& node) {
  if (f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) return false;
  const std::uint32_t id = f.can_id & CAN_SFF_MASK;
  if ((id & ~0x7Fu) != base) return false;
  node = static_cast<int>(id & 0x7Fu);
  return node != 0;
}

}  // namespace

FrameKind Classify(const can_frame& f, int* node) {
  if (f.can_id & CAN_ERR_FLAG) return FrameKind::kError;
  if (f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) return FrameKind::kUnknown;
  const std::uint32_t id = f.can_id & CAN_SFF_MASK;
  const int n = static_cast<int>(id & 0x7Fu);
  if (node) *node = n;
  if (n == 0) return FrameKind::kUnknown;
  switch (id & ~0x7Fu) {
    case kStatusBase: return FrameKind::kStatus;
    case kCommandBase: return FrameKind::kCommand;
    case kControlBase: return FrameKind::kControl;
    default: return FrameKind::kUnknown;
  }
}

// COMMAND, 8 bytes (MIT Mini Cheetah): q[15:8] q[7:0] | qd[11:4] | qd[3:0] kp[11:8] | kp[7:0] | kd[11:4] |
// kd[3:0] tau[11:8] | tau[7:0].
CodecStatus EncodeCommand(int node, const Scaling& s, const ImpedanceCommand& c, can_frame& out) {
  if (!NodeOk(node)) return CodecStatus::kBadNode;
  if (!Finite5(c.q, c.qd, c.kp, c.kd, c.tau)) return CodecStatus::kNonFinite;
  if (!In(c.q, s.q_min, s.q_max) || !In(c.qd, -s.qd_max, s.qd_max) || !In(c.kp, 0.0, s.kp_max) ||
      !In(c.kd, 0.0, s.kd_max) || !In(c.tau, -s.tau_max, s.tau_max))
    return CodecStatus::kOutOfRange;
  const std::uint32_t q = FloatToUint(c.q, s.q_min, s.q_max, 16);
  const std::uint32_t qd = FloatToUint(c.qd, -s.qd_max, s.qd_max, 12);
  const std::uint32_t kp = FloatToUint(c.kp, 0.0, s.kp_max, 12);
  const std::uint32_t kd = FloatToUint(c.kd, 0.0, s.kd_max, 12);
  const std::uint32_t t = FloatToUint(c.tau, -s.tau_max, s.tau_max, 12);
  Header(out, kCommandBase + static_cast<std::uint32_t>(node), 8);
  out.data[0] = static_cast<std::uint8_t>(q >> 8);
  out.data[1] = static_cast<std::uint8_t>(q & 0xFF);
  out.data[2] = static_cast<std::uint8_t>(qd >> 4);
  out.data[3] = static_cast<std::uint8_t>(((qd & 0xF) << 4) | (kp >> 8));
  out.data[4] = static_cast<std::uint8_t>(kp & 0xFF);
  out.data[5] = static_cast<std::uint8_t>(kd >> 4);
  out.data[6] = static_cast<std::uint8_t>(((kd & 0xF) << 4) | (t >> 8));
  out.data[7] = static_cast<std::uint8_t>(t & 0xFF);
  return CodecStatus::kOk;
}

CodecStatus DecodeCommand(const can_frame& f, const Scaling& s, int& node, ImpedanceCommand& c) {
  if (!IdOf(f, kCommandBase, node)) return CodecStatus::kWrongId;
  if (f.can_dlc != 8) return CodecStatus::kWrongLength;
  const std::uint8_t* d = f.data;
  const std::uint32_t q = (std::uint32_t{d[0]} << 8) | d[1];
  const std::uint32_t qd = (std::uint32_t{d[2]} << 4) | (d[3] >> 4);
  const std::uint32_t kp = ((std::uint32_t{d[3]} & 0xF) << 8) | d[4];
  const std::uint32_t kd = (std::uint32_t{d[5]} << 4) | (d[6] >> 4);
  const std::uint32_t t = ((std::uint32_t{d[6]} & 0xF) << 8) | d[7];
  c.q = UintToFloat(q, s.q_min, s.q_max, 16);
  c.qd = UintToFloat(qd, -s.qd_max, s.qd_max, 12);
  c.kp = UintToFloat(kp, 0.0, s.kp_max, 12);
  c.kd = UintToFloat(kd, 0.0, s.kd_max, 12);
  c.tau = UintToFloat(t, -s.tau_max, s.tau_max, 12);
  return CodecStatus::kOk;
}

// STATUS, 7 bytes: q[15:8] q[7:0] | qd[11:4] | qd[3:0] tau[11:8] | tau[7:0] | temperature + 40 |
// faults[5:0] << 2 | state[1:0].
CodecStatus EncodeStatus(int node, const Scaling& s, const Status& st, can_frame& out) {
  if (!NodeOk(node)) return CodecStatus::kBadNode;
  if (!std::isfinite(st.q) || !std::isfinite(st.qd) || !std::isfinite(st.tau)) return CodecStatus::kNonFinite;
  if (st.state != ActuatorState::kDisabled && st.state != ActuatorState::kEnabled && st.state != ActuatorState::kFault)
    return CodecStatus::kBadValue;
  if (st.faults & ~kAllFaults) return CodecStatus::kBadValue;
  // Measurements saturate at the range ends (a measurement beyond the range is still reported, clamped).
  const std::uint32_t q = FloatToUint(st.q, s.q_min, s.q_max, 16);
  const std::uint32_t qd = FloatToUint(st.qd, -s.qd_max, s.qd_max, 12);
  const std::uint32_t t = FloatToUint(st.tau, -s.tau_max, s.tau_max, 12);
  const int temp = st.temperature_c < -40 ? -40 : (st.temperature_c > 215 ? 215 : st.temperature_c);
  Header(out, kStatusBase + static_cast<std::uint32_t>(node), 7);
  out.data[0] = static_cast<std::uint8_t>(q >> 8);
  out.data[1] = static_cast<std::uint8_t>(q & 0xFF);
  out.data[2] = static_cast<std::uint8_t>(qd >> 4);
  out.data[3] = static_cast<std::uint8_t>(((qd & 0xF) << 4) | (t >> 8));
  out.data[4] = static_cast<std::uint8_t>(t & 0xFF);
  out.data[5] = static_cast<std::uint8_t>(temp + 40);
  out.data[6] = static_cast<std::uint8_t>((st.faults << 2) | static_cast<std::uint8_t>(st.state));
  return CodecStatus::kOk;
}

CodecStatus DecodeStatus(const can_frame& f, const Scaling& s, int& node, Status& st) {
  if (!IdOf(f, kStatusBase, node)) return CodecStatus::kWrongId;
  if (f.can_dlc != 7) return CodecStatus::kWrongLength;
  const std::uint8_t* d = f.data;
  const std::uint8_t state = d[6] & 0x3;
  if (state == 3) return CodecStatus::kBadValue;
  const std::uint32_t q = (std::uint32_t{d[0]} << 8) | d[1];
  const std::uint32_t qd = (std::uint32_t{d[2]} << 4) | (d[3] >> 4);
  const std::uint32_t t = ((std::uint32_t{d[3]} & 0xF) << 8) | d[4];
  st.q = UintToFloat(q, s.q_min, s.q_max, 16);
  st.qd = UintToFloat(qd, -s.qd_max, s.qd_max, 12);
  st.tau = UintToFloat(t, -s.tau_max, s.tau_max, 12);
  st.temperature_c = static_cast<int>(d[5]) - 40;
  st.faults = static_cast<std::uint8_t>(d[6] >> 2);
  st.state = static_cast<ActuatorState>(state);
  return CodecStatus::kOk;
}

CodecStatus EncodeControl(int node, ControlOp op, can_frame& out) {
  if (!NodeOk(node)) return CodecStatus::kBadNode;
  const auto v = static_cast<std::uint8_t>(op);
  if (v < 1 || v > 5) return CodecStatus::kBadValue;
  Header(out, kControlBase + static_cast<std::uint32_t>(node), 1);
  out.data[0] = v;
  return CodecStatus::kOk;
}

CodecStatus DecodeControl(const can_frame& f, int& node, ControlOp& op) {
  if (!IdOf(f, kControlBase, node)) return CodecStatus::kWrongId;
  if (f.can_dlc != 1) return CodecStatus::kWrongLength;
  if (f.data[0] < 1 || f.data[0] > 5) return CodecStatus::kBadValue;
  op = static_cast<ControlOp>(f.data[0]);
  return CodecStatus::kOk;
}

Resolution ResolutionOf(const Scaling& s) {
  return {(s.q_max - s.q_min) / 65535.0, 2 * s.qd_max / 4095.0, s.kp_max / 4095.0, s.kd_max / 4095.0,
          2 * s.tau_max / 4095.0};
}

}  // namespace alma::can
