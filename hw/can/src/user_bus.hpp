#pragma once
// Internal: the user-space bus backend (user_bus.cpp).
#include <memory>
#include <string>

#include "alma/can/bus.hpp"

namespace alma::can {
struct UserBusControl {
  virtual ~UserBusControl() = default;
  virtual void SetCorruptEvery(int n) = 0;
};
std::unique_ptr<Bus> OpenUserBus(const std::string& channel, const std::string& prefix);
std::unique_ptr<Bus> OpenSocketCanBus(const std::string& ifname);
}  // namespace alma::can
