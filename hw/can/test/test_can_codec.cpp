// Actuator protocol codec: golden frames, round trips over the full ranges, rejection of bad values and frames,
// config validation and the bus-load arithmetic.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <random>

#include "alma/can/config.hpp"
#include "alma/can/protocol.hpp"

namespace alma::can {
namespace {

std::vector<int> Bytes(const can_frame& f) { return std::vector<int>(f.data, f.data + f.can_dlc); }

TEST(CanCodec, GoldenCommandFrames) {
  const Scaling s;  // q +-12.5, qd +-45, kp 0..500, kd 0..5, tau +-18
  can_frame f;
  ASSERT_EQ(EncodeCommand(1, s, {0, 0, 0, 0, 0}, f), CodecStatus::kOk);
  EXPECT_EQ(f.can_id, 0x201u);
  EXPECT_EQ(Bytes(f), (std::vector<int>{0x80, 0x00, 0x80, 0x00, 0x00, 0x00, 0x08, 0x00}));
  ASSERT_EQ(EncodeCommand(127, s, {12.5, -45, 500, 5, -18}, f), CodecStatus::kOk);
  EXPECT_EQ(f.can_id, 0x27Fu);
  EXPECT_EQ(Bytes(f), (std::vector<int>{0xFF, 0xFF, 0x00, 0x0F, 0xFF, 0xFF, 0xF0, 0x00}));
  ASSERT_EQ(EncodeCommand(3, s, {1.0, 4.5, 100, 1, -2}, f), CodecStatus::kOk);
  EXPECT_EQ(Bytes(f), (std::vector<int>{0x8A, 0x3D, 0x8C, 0xC3, 0x33, 0x33, 0x37, 0x1C}));
}

TEST(CanCodec, GoldenStatusAndControlFrames) {
  const Scaling s;
  can_frame f;
  Status st;
  st.q = -0.5;
  st.qd = -3;
  st.tau = 3;
  st.temperature_c = 42;
  st.faults = kFaultCommandTimeout;
  st.state = ActuatorState::kEnabled;
  ASSERT_EQ(EncodeStatus(5, s, st, f), CodecStatus::kOk);
  EXPECT_EQ(f.can_id, 0x185u);
  EXPECT_EQ(Bytes(f), (std::vector<int>{0x7A, 0xE1, 0x77, 0x79, 0x55, 0x52, 0x41}));
  Status d;
  int node = 0;
  ASSERT_EQ(DecodeStatus(f, s, node, d), CodecStatus::kOk);
  EXPECT_EQ(node, 5);
  EXPECT_EQ(d.temperature_c, 42);
  EXPECT_EQ(d.faults, kFaultCommandTimeout);
  EXPECT_EQ(d.state, ActuatorState::kEnabled);
  ASSERT_EQ(EncodeControl(9, ControlOp::kClearFaults, f), CodecStatus::kOk);
  EXPECT_EQ(f.can_id, 0x609u);
  EXPECT_EQ(Bytes(f), (std::vector<int>{0x04}));
  ControlOp op;
  ASSERT_EQ(DecodeControl(f, node, op), CodecStatus::kOk);
  EXPECT_EQ(op, ControlOp::kClearFaults);
  EXPECT_EQ(Classify(f, &node), FrameKind::kControl);
}

TEST(CanCodec, RoundTripOverFullRanges) {
  Scaling s;
  s.q_min = -3.0;
  s.q_max = 7.0;
  s.qd_max = 20;
  s.kp_max = 1000;
  s.kd_max = 50;
  s.tau_max = 100;
  const Resolution r = ResolutionOf(s);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto pick = [&](double lo, double hi, int i) {  // ends of the range first, then random values
    if (i == 0) return lo;
    if (i == 1) return hi;
    return lo + (hi - lo) * u01(rng);
  };
  for (int i = 0; i < 20000; ++i) {
    ImpedanceCommand c{pick(s.q_min, s.q_max, i), pick(-s.qd_max, s.qd_max, i), pick(0, s.kp_max, i),
                       pick(0, s.kd_max, i), pick(-s.tau_max, s.tau_max, i)};
    can_frame f;
    ASSERT_EQ(EncodeCommand(7, s, c, f), CodecStatus::kOk);
    ImpedanceCommand d;
    int node = 0;
    ASSERT_EQ(DecodeCommand(f, s, node, d), CodecStatus::kOk);
    EXPECT_EQ(node, 7);
    EXPECT_LE(std::abs(d.q - c.q), 0.5 * r.q + 1e-12);
    EXPECT_LE(std::abs(d.qd - c.qd), 0.5 * r.qd + 1e-12);
    EXPECT_LE(std::abs(d.kp - c.kp), 0.5 * r.kp + 1e-12);
    EXPECT_LE(std::abs(d.kd - c.kd), 0.5 * r.kd + 1e-12);
    EXPECT_LE(std::abs(d.tau - c.tau), 0.5 * r.tau + 1e-12);
    // Encoding the decoded value gives the same bytes (the codec is idempotent on its grid).
    can_frame g;
    ASSERT_EQ(EncodeCommand(7, s, d, g), CodecStatus::kOk);
    EXPECT_EQ(Bytes(f), Bytes(g));

    Status st;
    st.q = c.q;
    st.qd = c.qd;
    st.tau = c.tau;
    st.temperature_c = -40 + i % 256;
    st.faults = static_cast<std::uint8_t>(i % 64);
    st.state = static_cast<ActuatorState>(i % 3);
    ASSERT_EQ(EncodeStatus(7, s, st, f), CodecStatus::kOk);
    Status sd;
    ASSERT_EQ(DecodeStatus(f, s, node, sd), CodecStatus::kOk);
    EXPECT_LE(std::abs(sd.q - st.q), 0.5 * r.q + 1e-12);
    EXPECT_LE(std::abs(sd.qd - st.qd), 0.5 * r.qd + 1e-12);
    EXPECT_LE(std::abs(sd.tau - st.tau), 0.5 * r.tau + 1e-12);
    EXPECT_EQ(sd.temperature_c, st.temperature_c);
    EXPECT_EQ(sd.faults, st.faults);
    EXPECT_EQ(sd.state, st.state);
  }
  // Every 16-bit / 12-bit code decodes inside its range and re-encodes to itself.
  for (std::uint32_t u = 0; u < 65536; ++u) {
    const double x = UintToFloat(u, s.q_min, s.q_max, 16);
    EXPECT_GE(x, s.q_min - 1e-12);
    EXPECT_LE(x, s.q_max + 1e-12);
    EXPECT_EQ(FloatToUint(x, s.q_min, s.q_max, 16), u);
    if (u < 4096) {
      EXPECT_EQ(FloatToUint(UintToFloat(u, -s.tau_max, s.tau_max, 12), -s.tau_max, s.tau_max, 12), u);
    }
  }
}

TEST(CanCodec, RejectsOutOfRangeNonFiniteAndMalformed) {
  const Scaling s;
  can_frame f;
  EXPECT_EQ(EncodeCommand(1, s, {NAN, 0, 0, 0, 0}, f), CodecStatus::kNonFinite);
  EXPECT_EQ(EncodeCommand(1, s, {0, 0, 0, 0, INFINITY}, f), CodecStatus::kNonFinite);
  EXPECT_EQ(EncodeCommand(1, s, {13, 0, 0, 0, 0}, f), CodecStatus::kOutOfRange);
  EXPECT_EQ(EncodeCommand(1, s, {0, 0, -1, 0, 0}, f), CodecStatus::kOutOfRange);
  EXPECT_EQ(EncodeCommand(1, s, {0, 0, 0, 5.1, 0}, f), CodecStatus::kOutOfRange);
  EXPECT_EQ(EncodeCommand(1, s, {0, 0, 0, 0, -18.01}, f), CodecStatus::kOutOfRange);
  EXPECT_EQ(EncodeCommand(0, s, {0, 0, 0, 0, 0}, f), CodecStatus::kBadNode);
  EXPECT_EQ(EncodeCommand(128, s, {0, 0, 0, 0, 0}, f), CodecStatus::kBadNode);
  Status st;
  st.faults = 0x40;
  EXPECT_EQ(EncodeStatus(1, s, st, f), CodecStatus::kBadValue);

  ASSERT_EQ(EncodeCommand(2, s, {0, 0, 0, 0, 0}, f), CodecStatus::kOk);
  ImpedanceCommand c;
  Status d;
  int node;
  EXPECT_EQ(DecodeStatus(f, s, node, d), CodecStatus::kWrongId);  // a COMMAND is no STATUS
  can_frame g = f;
  g.can_dlc = 7;
  EXPECT_EQ(DecodeCommand(g, s, node, c), CodecStatus::kWrongLength);
  g = f;
  g.can_id |= CAN_EFF_FLAG;
  EXPECT_EQ(DecodeCommand(g, s, node, c), CodecStatus::kWrongId);
  g = f;
  g.can_id = 0x200;  // node 0
  EXPECT_EQ(DecodeCommand(g, s, node, c), CodecStatus::kWrongId);
  ASSERT_EQ(EncodeStatus(2, s, Status{}, f), CodecStatus::kOk);
  f.data[6] |= 3;  // state 3 is undefined
  EXPECT_EQ(DecodeStatus(f, s, node, d), CodecStatus::kBadValue);
  ASSERT_EQ(EncodeControl(2, ControlOp::kEnable, f), CodecStatus::kOk);
  f.data[0] = 0x77;
  ControlOp op;
  EXPECT_EQ(DecodeControl(f, node, op), CodecStatus::kBadValue);
}

const char* kGoodConfig = R"(
cycle_hz: 1000
buses:
  - name: a
    interface: user:a
    actuators:
      - {joint: J1, node: 1, tau_max: 100}
      - {joint: J2, node: 2}
  - name: b
    interface: socketcan:can1
    bitrate: 500000
    actuators:
      - {joint: J3, node: 1}
)";

TEST(CanConfig, ParsesAndComputesLoad) {
  const CanConfig c = ParseCanConfig(YAML::Load(kGoodConfig), "good.yaml");
  ASSERT_EQ(c.buses.size(), 2u);
  EXPECT_EQ(c.buses[0].actuators[0].scaling.tau_max, 100.0);
  EXPECT_EQ(c.buses[1].bitrate, 500000);
  int b, a;
  ASSERT_TRUE(c.Find("J3", b, a));
  EXPECT_EQ(b, 1);
  EXPECT_EQ(a, 0);
  EXPECT_EQ(WorstCaseFrameBits(8), 135);  // 64 data + 47 fixed + 24 stuff bits
  EXPECT_EQ(WorstCaseFrameBits(7), 125);
  EXPECT_EQ(WorstCaseFrameBits(0), 55);
  const auto load = ComputeBusLoad(c);
  EXPECT_EQ(load[0].bits_per_cycle, 2 * 260);
  EXPECT_DOUBLE_EQ(load[0].load, 520.0 * 1000 / 1e6);
  EXPECT_DOUBLE_EQ(load[1].load, 260.0 * 1000 / 5e5);
}

TEST(CanConfig, ShippedLayoutFitsTheBus) {
  const CanConfig c = LoadCanConfig(std::string(ALMA_SOURCE_DIR) + "/config/hw/alma_c_can.yaml");
  EXPECT_EQ(c.NumActuators(), 18u);
  for (const auto& l : ComputeBusLoad(c)) EXPECT_LT(l.load, 0.8) << l.name;
}

TEST(CanConfig, BadConfigsNameTheKey) {
  auto error = [](const std::string& yaml) {
    try {
      ParseCanConfig(YAML::Load(yaml), "bad.yaml");
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string e = error("buses:\n  - {name: a, interface: user:a, actuators: [{joint: J1, node: 1}, {joint: J2, node: 1}]}\n");
  EXPECT_NE(e.find("buses[0].actuators[1].node"), std::string::npos) << e;
  EXPECT_NE(e.find("used twice"), std::string::npos) << e;
  e = error("buses:\n  - {name: a, interface: user:a, actuators: [{joint: J1, node: 200}]}\n");
  EXPECT_NE(e.find("buses[0].actuators[0].node"), std::string::npos) << e;
  e = error("buses:\n  - {name: a, interface: can0, actuators: [{joint: J1, node: 1, kp_mx: 3}]}\n");
  EXPECT_NE(e.find("buses[0].interface"), std::string::npos) << e;
  EXPECT_NE(e.find("kp_mx"), std::string::npos) << e;
  e = error("buses:\n  - {name: a, interface: user:a, actuators: [{joint: J1, node: 1, q_min: 2, q_max: 1}]}\n");
  EXPECT_NE(e.find("q_min"), std::string::npos) << e;
  e = error("cycle_hz: 1000\n");
  EXPECT_NE(e.find("buses"), std::string::npos) << e;
  EXPECT_THROW(LoadCanConfig("/nonexistent/can.yaml"), std::runtime_error);
}

}  // namespace
}  // namespace alma::can
