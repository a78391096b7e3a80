// SocketCAN backend: a raw CAN socket bound to one interface, with acceptance filters, every error class reported
// as error frames (CAN_RAW_ERR_FILTER = CAN_ERR_MASK) and bus-off tracked from CAN_ERR_BUSOFF / CAN_ERR_RESTARTED
// (the kernel restarts the controller after `ip link set canX type can restart-ms N`).
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <mutex>
#include <stdexcept>

#include "alma/can/bus.hpp"
#include "user_bus.hpp"

namespace alma::can {
namespace {

class SocketCanBus final : public Bus {
 public:
  explicit SocketCanBus(const std::string& ifname) {
    name_ = "socketcan:" + ifname;
    fd_ = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
    if (fd_ < 0) {
      throw std::runtime_error("CAN bus '" + name_ + "': socket(PF_CAN): " + std::strerror(errno) +
                               (errno == EAFNOSUPPORT ? " (this kernel has no CAN support; use a user: bus)" : ""));
    }
    if (ifname.empty() || ifname.size() >= IFNAMSIZ) Fail("interface name must have 1..15 characters");
    ifreq ifr{};
    std::strncpy(ifr.ifr_name, ifname.c_str(), IFNAMSIZ - 1);
    if (ioctl(fd_, SIOCGIFINDEX, &ifr) < 0) Fail(std::string("no such interface: ") + std::strerror(errno));
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) Fail(std::string("bind: ") + std::strerror(errno));
    SetErrorReporting(true);
  }
  ~SocketCanBus() override {
    if (fd_ >= 0) close(fd_);
  }

  BusResult Send(const can_frame& frame) override {
    if (bus_off_.load(std::memory_order_acquire)) return BusResult::kBusOff;
    const ssize_t n = write(fd_, &frame, sizeof frame);
    if (n == static_cast<ssize_t>(sizeof frame)) {
      tx_.fetch_add(1, std::memory_order_relaxed);
      return BusResult::kOk;
    }
    tx_dropped_.fetch_add(1, std::memory_order_relaxed);
    if (n < 0 && errno == ENETDOWN) {
      bus_off_.store(true);
      return BusResult::kBusOff;
    }
    return BusResult::kError;  // ENOBUFS: the tx queue is full
  }

  BusResult Receive(can_frame& frame, std::int64_t timeout_us) override {
    pollfd p{fd_, POLLIN, 0};
    timespec ts{static_cast<time_t>(timeout_us / 1000000), static_cast<long>(timeout_us % 1000000) * 1000};
    const int r = ppoll(&p, 1, timeout_us < 0 ? nullptr : &ts, nullptr);
    if (r == 0) return BusResult::kTimeout;
    if (r < 0) return errno == EINTR ? BusResult::kTimeout : BusResult::kError;
    const ssize_t n = read(fd_, &frame, sizeof frame);
    if (n != static_cast<ssize_t>(sizeof frame)) return BusResult::kError;
    if (frame.can_id & CAN_ERR_FLAG) {
      rx_errors_.fetch_add(1, std::memory_order_relaxed);
      if (frame.can_id & CAN_ERR_BUSOFF) {
        bus_off_.store(true);
        bus_off_count_.fetch_add(1);
      }
      if (frame.can_id & CAN_ERR_RESTARTED) bus_off_.store(false);
    } else {
      rx_.fetch_add(1, std::memory_order_relaxed);
    }
    return BusResult::kOk;
  }

  void SetFilters(const std::vector<Filter>& filters) override {
    std::vector<can_filter> f;
    for (const Filter& x : filters) f.push_back({x.id, x.mask});
    if (setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, f.empty() ? nullptr : f.data(),
                   static_cast<socklen_t>(f.size() * sizeof(can_filter))) < 0)
      Fail(std::string("CAN_RAW_FILTER: ") + std::strerror(errno));
  }
  void SetErrorReporting(bool on) override {
    const can_err_mask_t mask = on ? CAN_ERR_MASK : 0;
    if (setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof mask) < 0)
      Fail(std::string("CAN_RAW_ERR_FILTER: ") + std::strerror(errno));
  }
  BusCounters Counters() const override {
    BusCounters c;
    c.tx = tx_.load();
    c.rx = rx_.load();
    c.tx_dropped = tx_dropped_.load();
    c.rx_errors = rx_errors_.load();
    c.bus_off = bus_off_count_.load();
    return c;
  }
  int Fd() const override { return fd_; }

 private:
  [[noreturn]] void Fail(const std::string& why) {
    close(fd_);
    fd_ = -1;
    throw std::runtime_error("CAN bus '" + name_ + "': " + why);
  }
  int fd_ = -1;
  std::atomic<bool> bus_off_{false};
  std::atomic<std::uint64_t> tx_{0}, rx_{0}, tx_dropped_{0}, rx_errors_{0}, bus_off_count_{0};
};

}  // namespace

std::unique_ptr<Bus> OpenSocketCanBus(const std::string& ifname) { return std::make_unique<SocketCanBus>(ifname); }

bool SocketCanAvailable(std::string* why) {
  const int fd = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    if (why) *why = std::string("socket(PF_CAN, SOCK_RAW, CAN_RAW) failed: ") + std::strerror(errno);
    return false;
  }
  close(fd);
  return true;
}

}  // namespace alma::can
