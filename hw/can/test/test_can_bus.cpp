// CAN buses: the user-space bus (several endpoints, filters, CRC-error injection, bus-off injection, endpoints
// that leave), frame text, and SocketCAN (skipped where the kernel has no PF_CAN).
#include <gtest/gtest.h>
#include <unistd.h>

#include <thread>

#include "alma/can/bus.hpp"

namespace alma::can {
namespace {

std::string Prefix() { return "test" + std::to_string(::getpid()) + "/"; }

can_frame Frame(std::uint32_t id, std::uint8_t b0) {
  can_frame f{};
  f.can_id = id;
  f.can_dlc = 2;
  f.data[0] = b0;
  f.data[1] = 0xAB;
  return f;
}

// Receives the next data frame (skipping nothing): returns false on timeout.
bool Next(Bus& bus, can_frame& f, std::int64_t timeout_us = 2000000) { return bus.Receive(f, timeout_us) == BusResult::kOk; }

TEST(UserBus, EveryOtherEndpointSeesEveryFrame) {
  auto a = OpenBus("user:mesh", Prefix());
  auto b = OpenBus("user:mesh", Prefix());
  auto c = OpenBus("mesh", Prefix());  // bare name = user:
  auto other = OpenBus("user:other", Prefix());
  for (int i = 0; i < 100; ++i) ASSERT_EQ(a->Send(Frame(0x100 + i, static_cast<std::uint8_t>(i))), BusResult::kOk);
  for (Bus* r : {b.get(), c.get()}) {
    for (int i = 0; i < 100; ++i) {
      can_frame f;
      ASSERT_TRUE(Next(*r, f)) << i;
      EXPECT_EQ(f.can_id, static_cast<std::uint32_t>(0x100 + i));  // in order
      EXPECT_EQ(f.data[0], i);
      EXPECT_EQ(f.can_dlc, 2);
    }
  }
  can_frame f;
  EXPECT_EQ(a->Receive(f, 20000), BusResult::kTimeout);      // not to itself
  EXPECT_EQ(other->Receive(f, 20000), BusResult::kTimeout);  // other channel
  // b answers; a and c hear it.
  ASSERT_EQ(b->Send(Frame(0x7FF, 1)), BusResult::kOk);
  ASSERT_TRUE(Next(*a, f));
  EXPECT_EQ(f.can_id, 0x7FFu);
  ASSERT_TRUE(Next(*c, f));
  // c leaves; a still reaches b, and a new endpoint joins.
  c.reset();
  auto d = OpenBus("user:mesh", Prefix());
  ASSERT_EQ(a->Send(Frame(0x123, 9)), BusResult::kOk);
  ASSERT_TRUE(Next(*b, f));
  EXPECT_EQ(f.can_id, 0x123u);
  ASSERT_TRUE(Next(*d, f));
  EXPECT_EQ(f.can_id, 0x123u);
  EXPECT_EQ(b->Receive(f, 20000), BusResult::kTimeout);  // exactly once
}

TEST(UserBus, FiltersAndThreads) {
  auto a = OpenBus("user:filters", Prefix());
  auto b = OpenBus("user:filters", Prefix());
  b->SetFilters({{0x180, 0x780}});  // STATUS frames only
  std::thread sender([&] {
    for (int i = 0; i < 1000; ++i) a->Send(Frame(i % 2 ? 0x181 : 0x201, static_cast<std::uint8_t>(i)));
  });
  int got = 0;
  can_frame f;
  while (got < 500 && Next(*b, f)) {
    EXPECT_EQ(f.can_id, 0x181u);
    ++got;
  }
  sender.join();
  EXPECT_EQ(got, 500);
  EXPECT_EQ(b->Receive(f, 20000), BusResult::kTimeout);
}

TEST(UserBus, CorruptedFramesArriveAsCrcErrors) {
  auto a = OpenBus("user:crc", Prefix());
  auto b = OpenBus("user:crc", Prefix());
  SetUserBusCorruptEvery(*a, 3);
  int data = 0, errors = 0;
  for (int i = 0; i < 30; ++i) a->Send(Frame(0x181, static_cast<std::uint8_t>(i)));
  can_frame f;
  while (Next(*b, f, 100000)) {
    if (f.can_id & CAN_ERR_FLAG) {
      EXPECT_TRUE(f.can_id & CAN_ERR_PROT);
      EXPECT_EQ(f.data[3], CAN_ERR_PROT_LOC_CRC_SEQ);
      ++errors;
    } else {
      EXPECT_EQ(f.can_id, 0x181u);  // an intact frame is never altered
      ++data;
    }
  }
  EXPECT_EQ(errors, 10);
  EXPECT_EQ(data, 20);
  EXPECT_EQ(b->Counters().rx_errors, 10u);
  // Without error reporting a corrupted frame simply disappears.
  b->SetErrorReporting(false);
  for (int i = 0; i < 3; ++i) a->Send(Frame(0x181, 1));
  int n = 0;
  while (Next(*b, f, 100000)) {
    ++n;
    EXPECT_FALSE(f.can_id & CAN_ERR_FLAG);
  }
  EXPECT_EQ(n, 2);
}

TEST(UserBus, BusOffInjection) {
  auto a = OpenBus("user:boff", Prefix());
  auto b = OpenBus("user:boff", Prefix());
  ASSERT_TRUE(InjectUserBusOff("boff", 200, Prefix()));
  can_frame f;
  ASSERT_TRUE(Next(*a, f));
  EXPECT_TRUE((f.can_id & CAN_ERR_FLAG) && (f.can_id & CAN_ERR_BUSOFF));
  EXPECT_EQ(a->Send(Frame(0x100, 0)), BusResult::kBusOff);
  ASSERT_TRUE(Next(*b, f));
  EXPECT_TRUE(f.can_id & CAN_ERR_BUSOFF);
  // After the bus-off time the controller restarts (an error frame says so) and frames flow again.
  ASSERT_TRUE(Next(*a, f, 2000000));
  EXPECT_TRUE(f.can_id & CAN_ERR_RESTARTED);
  ASSERT_EQ(a->Send(Frame(0x100, 5)), BusResult::kOk);
  do {
    ASSERT_TRUE(Next(*b, f));
  } while (f.can_id & CAN_ERR_FLAG);  // b's own restart notice first
  EXPECT_EQ(f.can_id, 0x100u);
  EXPECT_EQ(a->Counters().bus_off, 1u);
}

TEST(CanFrameText, ParseAndFormat) {
  can_frame f;
  ASSERT_TRUE(ParseFrame("201#8000800000000800", f));
  EXPECT_EQ(f.can_id, 0x201u);
  EXPECT_EQ(f.can_dlc, 8);
  EXPECT_EQ(f.data[6], 0x08);
  EXPECT_EQ(FormatFrame(f), "201   [8]  80 00 80 00 00 00 08 00");
  ASSERT_TRUE(ParseFrame("12345678#01.02", f));
  EXPECT_EQ(f.can_id, 0x12345678u | CAN_EFF_FLAG);
  EXPECT_EQ(f.can_dlc, 2);
  ASSERT_TRUE(ParseFrame("605#", f));
  EXPECT_EQ(f.can_dlc, 0);
  ASSERT_TRUE(ParseFrame("123#R", f));
  EXPECT_TRUE(f.can_id & CAN_RTR_FLAG);
  std::string why;
  EXPECT_FALSE(ParseFrame("800#00", f, &why));
  EXPECT_NE(why.find("7FF"), std::string::npos);
  EXPECT_FALSE(ParseFrame("123#0", f, &why));
  EXPECT_FALSE(ParseFrame("123#001122334455667788", f, &why));
  EXPECT_FALSE(ParseFrame("12G#00", f, &why));
  EXPECT_FALSE(ParseFrame("12300", f, &why));
  EXPECT_THROW(OpenBus("serial:x"), std::runtime_error);
}

TEST(SocketCan, RawSocketOnVcan) {
  std::string why;
  if (!SocketCanAvailable(&why)) GTEST_SKIP() << "no SocketCAN on this kernel (" << why << "): PF_CAN tests skipped";
  // Needs a vcan interface: ip link add dev vcan0 type vcan && ip link set up vcan0.
  std::unique_ptr<Bus> a, b;
  try {
    a = OpenBus("socketcan:vcan0");
    b = OpenBus("socketcan:vcan0");
  } catch (const std::exception& e) {
    GTEST_SKIP() << "PF_CAN exists but vcan0 does not: " << e.what();
  }
  b->SetFilters({{0x181, CAN_SFF_MASK}});
  ASSERT_EQ(a->Send(Frame(0x201, 1)), BusResult::kOk);
  ASSERT_EQ(a->Send(Frame(0x181, 2)), BusResult::kOk);
  can_frame f;
  ASSERT_TRUE(Next(*b, f));
  EXPECT_EQ(f.can_id, 0x181u);
  EXPECT_EQ(f.data[0], 2);
}

TEST(SocketCan, ClearErrorWithoutPfCan) {
  std::string why;
  if (SocketCanAvailable(&why)) GTEST_SKIP() << "PF_CAN is available here";
  try {
    OpenBus("socketcan:can0");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("socketcan:can0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no CAN support"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace alma::can
