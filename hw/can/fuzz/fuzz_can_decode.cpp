// Fuzz target: any 16 bytes as a struct can_frame (plus scaling bytes) through every decoder and the classifier.
// Decoders must never crash, and whatever they accept must re-encode to a valid frame.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "alma/can/protocol.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace alma::can;
  can_frame f{};
  std::memcpy(&f, data, size < sizeof f ? size : sizeof f);
  Scaling s;
  if (size > sizeof f) s.tau_max = 1.0 + data[sizeof f];  // vary one range
  int node = -1;
  (void)Classify(f, &node);
  ImpedanceCommand c;
  if (DecodeCommand(f, s, node, c) == CodecStatus::kOk) {
    if (node < 1 || node > kMaxNodeId || !std::isfinite(c.q + c.qd + c.kp + c.kd + c.tau)) std::abort();
    can_frame g;
    if (EncodeCommand(node, s, c, g) != CodecStatus::kOk || std::memcmp(g.data, f.data, 8) != 0) std::abort();
  }
  Status st;
  if (DecodeStatus(f, s, node, st) == CodecStatus::kOk) {
    can_frame g;
    if (EncodeStatus(node, s, st, g) != CodecStatus::kOk || std::memcmp(g.data, f.data, 7) != 0) std::abort();
  }
  ControlOp op;
  if (DecodeControl(f, node, op) == CodecStatus::kOk) {
    can_frame g;
    if (EncodeControl(node, op, g) != CodecStatus::kOk || g.data[0] != f.data[0]) std::abort();
  }
  return 0;
}
