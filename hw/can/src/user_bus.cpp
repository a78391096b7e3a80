// User-space CAN bus: every endpoint of a channel binds a listening Unix-domain SOCK_SEQPACKET socket at an
// abstract address "\0<prefix>alma-can/<channel>/<slot>" (slot 0..63, the first free one) and connects to every
// other bound slot, so the endpoints form a full mesh of connections (SEQPACKET keeps message boundaries and, unlike
// datagram sockets, has no 10-message queue limit). The connecting side first sends HELLO(slot); when two endpoints
// connected to each other at the same time, the connection opened by the lower slot is kept on both sides.
// Messages (length tells the kind): 18 bytes = struct can_frame (16) + CRC-15 (2, the physical layer's check, so
// that injected line corruption shows as a CRC error frame); 4 bytes = HELLO; 6 bytes = bus-off injection.
#include <poll.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <mutex>
#include <stdexcept>

#include "alma/can/bus.hpp"
#include "user_bus.hpp"

namespace alma::can {
namespace {

constexpr int kSlots = 64;
constexpr int kPending = 16;
constexpr std::uint32_t kListenTag = 1000, kPendingTag = 100;
constexpr size_t kFrameMsg = sizeof(can_frame) + 2;

std::uint64_t NowNs() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}

std::uint16_t Crc15(const std::uint8_t* data, size_t n) {  // CAN CRC-15, polynomial 0x4599
  std::uint16_t crc = 0;
  for (size_t i = 0; i < n; ++i) {
    for (int b = 7; b >= 0; --b) {
      const bool bit = ((data[i] >> b) & 1) ^ ((crc >> 14) & 1);
      crc = static_cast<std::uint16_t>((crc << 1) & 0x7FFF);
      if (bit) crc ^= 0x4599;
    }
  }
  return crc;
}

socklen_t Address(const std::string& prefix, const std::string& channel, int slot, sockaddr_un& a) {
  std::memset(&a, 0, sizeof a);
  a.sun_family = AF_UNIX;
  const std::string name = prefix + "alma-can/" + channel + "/" + std::to_string(slot);
  const size_t n = std::min(name.size(), sizeof(a.sun_path) - 2);
  std::memcpy(a.sun_path + 1, name.data(), n);  // sun_path[0] = 0: abstract namespace
  return static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + 1 + n);
}

class UserBus final : public Bus, public UserBusControl {
 public:
  UserBus(const std::string& channel, const std::string& prefix) : channel_(channel), prefix_(prefix) {
    name_ = "user:" + channel;
    if (channel.empty() || channel.size() > 80) throw std::runtime_error("CAN bus '" + name_ + "': channel name must have 1..80 characters");
    for (int& fd : conn_) fd = -1;
    for (int& fd : pending_) fd = -1;
    ep_ = epoll_create1(EPOLL_CLOEXEC);
    if (ep_ < 0) throw std::runtime_error("CAN bus '" + name_ + "': epoll_create1: " + std::strerror(errno));
    for (int s = 0; s < kSlots && slot_ < 0; ++s) {
      const int fd = socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
      if (fd < 0) throw std::runtime_error("CAN bus '" + name_ + "': socket: " + std::strerror(errno));
      sockaddr_un a;
      const socklen_t len = Address(prefix_, channel_, s, a);
      if (bind(fd, reinterpret_cast<sockaddr*>(&a), len) == 0 && listen(fd, kSlots) == 0) {
        listen_ = fd;
        slot_ = s;
      } else {
        close(fd);
      }
    }
    if (slot_ < 0) throw std::runtime_error("CAN bus '" + name_ + "': all " + std::to_string(kSlots) + " endpoint slots are in use");
    Watch(listen_, kListenTag);
    for (int s = 0; s < kSlots; ++s) {
      if (s == slot_) continue;
      const int fd = socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
      sockaddr_un a;
      const socklen_t len = Address(prefix_, channel_, s, a);
      if (fd >= 0) Buffers(fd);
      if (fd >= 0 && connect(fd, reinterpret_cast<sockaddr*>(&a), len) == 0) {
        const std::uint8_t hello[4] = {'H', 'L', static_cast<std::uint8_t>(slot_), 0};
        if (send(fd, hello, sizeof hello, MSG_NOSIGNAL) == static_cast<ssize_t>(sizeof hello)) {
          conn_[s] = fd;
          conn_mine_[s] = true;
          Watch(fd, static_cast<std::uint32_t>(s));
          continue;
        }
      }
      if (fd >= 0) close(fd);
    }
  }

  ~UserBus() override {
    for (int fd : conn_)
      if (fd >= 0) close(fd);
    for (int fd : pending_)
      if (fd >= 0) close(fd);
    if (listen_ >= 0) close(listen_);
    if (ep_ >= 0) close(ep_);
  }

  BusResult Send(const can_frame& frame) override {
    if (NowNs() < busoff_until_.load(std::memory_order_acquire)) return BusResult::kBusOff;
    std::uint8_t msg[kFrameMsg];
    std::memcpy(msg, &frame, sizeof frame);
    const std::uint16_t crc = Crc15(msg, sizeof frame);
    msg[16] = static_cast<std::uint8_t>(crc & 0xFF);
    msg[17] = static_cast<std::uint8_t>(crc >> 8);
    const int every = corrupt_every_.load(std::memory_order_relaxed);
    if (every > 0 && ++sent_for_corruption_ % static_cast<std::uint64_t>(every) == 0) {
      const std::uint64_t bit = (sent_for_corruption_ / static_cast<std::uint64_t>(every)) * 37 % (8 * 13);
      const size_t byte = bit / 8 < 5 ? bit / 8 : bit / 8 + 3;  // id (4), dlc (1), data (8): skip the padding
      msg[byte] ^= static_cast<std::uint8_t>(1u << (bit % 8));
    }
    ServicePending();  // endpoints that joined since: they get this frame too
    std::lock_guard<std::mutex> lock(mutex_);
    for (int s = 0; s < kSlots; ++s) {
      if (conn_[s] < 0) continue;
      const ssize_t n = send(conn_[s], msg, sizeof msg, MSG_DONTWAIT | MSG_NOSIGNAL);
      if (n == static_cast<ssize_t>(sizeof msg)) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
        ++counters_.tx_dropped;  // that receiver's queue is full (it stopped reading): the frame is lost for it
      } else {
        DropLocked(s);
      }
    }
    ++counters_.tx;
    return BusResult::kOk;
  }

  BusResult Receive(can_frame& frame, std::int64_t timeout_us) override {
    const std::uint64_t deadline = timeout_us < 0 ? ~0ull : NowNs() + static_cast<std::uint64_t>(timeout_us) * 1000ull;
    for (;;) {
      if (restarted_pending_ && NowNs() >= busoff_until_.load()) {
        restarted_pending_ = false;
        if (error_reporting_) {
          ErrorFrame(frame, CAN_ERR_RESTARTED, 0, 0);
          return BusResult::kOk;
        }
      }
      epoll_event ev[8];
      int n = epoll_wait(ep_, ev, 8, 0);
      if (n == 0) {
        const std::uint64_t now = NowNs();
        if (now >= deadline) return BusResult::kTimeout;
        std::uint64_t wait_ns = deadline - now;
        if (restarted_pending_) {
          const std::uint64_t until = busoff_until_.load();
          if (until > now && until - now < wait_ns) wait_ns = until - now;
        }
        pollfd p{ep_, POLLIN, 0};
        timespec ts{static_cast<time_t>(wait_ns / 1000000000ull), static_cast<long>(wait_ns % 1000000000ull)};
        if (timeout_us < 0 && !restarted_pending_) ppoll(&p, 1, nullptr, nullptr);
        else ppoll(&p, 1, &ts, nullptr);
        continue;
      }
      if (n < 0) {
        if (errno == EINTR) continue;
        return BusResult::kError;
      }
      for (int i = 0; i < n; ++i) {
        const std::uint32_t tag = ev[i].data.u32;
        if (tag == kListenTag) {
          Accept();
          continue;
        }
        const bool pending = tag >= kPendingTag && tag < kPendingTag + kPending;
        const int index = pending ? static_cast<int>(tag - kPendingTag) : static_cast<int>(tag);
        std::uint8_t msg[32];
        ssize_t r;
        {
          std::lock_guard<std::mutex> lock(mutex_);
          const int fd = pending ? pending_[index] : conn_[index];
          if (fd < 0) continue;
          r = recv(fd, msg, sizeof msg, MSG_DONTWAIT);
        }
        if (r < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) continue;
        if (r <= 0) {
          std::lock_guard<std::mutex> lock(mutex_);
          if (pending) ClosePendingLocked(index);
          else DropLocked(index);
          continue;
        }
        if (pending) {
          if (r == 4 && msg[0] == 'H' && msg[1] == 'L') Promote(index, msg[2]);
          else {
            std::lock_guard<std::mutex> lock(mutex_);
            ClosePendingLocked(index);  // protocol violation
          }
          continue;
        }
        if (r == 6 && msg[0] == 'B' && msg[1] == 'O') {
          std::uint32_t ms = 0;
          std::memcpy(&ms, msg + 2, 4);
          busoff_until_.store(NowNs() + std::uint64_t{ms} * 1000000ull);
          restarted_pending_ = true;
          bus_off_.fetch_add(1);
          if (error_reporting_) {
            ErrorFrame(frame, CAN_ERR_BUSOFF, 0, 0);
            return BusResult::kOk;
          }
          continue;
        }
        if (r != static_cast<ssize_t>(kFrameMsg)) {
          rx_errors_.fetch_add(1);
          continue;
        }
        if (NowNs() < busoff_until_.load()) continue;  // bus-off: the controller hears nothing
        const std::uint16_t crc = static_cast<std::uint16_t>(msg[16] | (msg[17] << 8));
        if (Crc15(msg, sizeof(can_frame)) != crc) {
          rx_errors_.fetch_add(1);
          if (error_reporting_) {
            ErrorFrame(frame, CAN_ERR_PROT, CAN_ERR_PROT_UNSPEC, CAN_ERR_PROT_LOC_CRC_SEQ);
            return BusResult::kOk;
          }
          continue;
        }
        std::memcpy(&frame, msg, sizeof frame);
        if (!Accepts(frame)) continue;
        rx_.fetch_add(1, std::memory_order_relaxed);
        return BusResult::kOk;
      }
    }
  }

  void SetFilters(const std::vector<Filter>& filters) override {
    std::lock_guard<std::mutex> lock(mutex_);
    n_filters_ = std::min(filters.size(), filters_.size());
    for (size_t i = 0; i < n_filters_; ++i) filters_[i] = filters[i];
  }
  void SetErrorReporting(bool on) override { error_reporting_ = on; }
  BusCounters Counters() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    BusCounters c = counters_;
    c.rx = rx_.load();
    c.rx_errors = rx_errors_.load();
    c.bus_off = bus_off_.load();
    return c;
  }
  int Fd() const override { return ep_; }
  void SetCorruptEvery(int n) override { corrupt_every_.store(n); }

  bool SendBusOff(std::uint32_t duration_ms) {
    std::uint8_t msg[6] = {'B', 'O', 0, 0, 0, 0};
    std::memcpy(msg + 2, &duration_ms, 4);
    std::lock_guard<std::mutex> lock(mutex_);
    bool any = false;
    for (int s = 0; s < kSlots; ++s)
      if (conn_[s] >= 0) any |= send(conn_[s], msg, sizeof msg, MSG_NOSIGNAL) == static_cast<ssize_t>(sizeof msg);
    return any;
  }

 private:
  // Room for about 4000 queued frames per connection (root may exceed wmem_max; otherwise the default stays).
  static void Buffers(int fd) {
    const int bytes = 4 << 20;
    if (setsockopt(fd, SOL_SOCKET, SO_SNDBUFFORCE, &bytes, sizeof bytes) != 0)
      setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &bytes, sizeof bytes);
  }
  void Watch(int fd, std::uint32_t tag) {
    epoll_event ev{};
    ev.events = EPOLLIN;
    ev.data.u32 = tag;
    epoll_ctl(ep_, EPOLL_CTL_ADD, fd, &ev);
  }
  void Accept() {
    for (;;) {
      const int fd = accept4(listen_, nullptr, nullptr, SOCK_CLOEXEC);
      if (fd < 0) return;
      Buffers(fd);
      std::lock_guard<std::mutex> lock(mutex_);
      int i = 0;
      while (i < kPending && pending_[i] >= 0) ++i;
      if (i == kPending) {
        close(fd);
        continue;
      }
      pending_[i] = fd;
      Watch(fd, kPendingTag + static_cast<std::uint32_t>(i));
    }
  }
  // Accepts new connections and reads their HELLO without waiting (they send it right after connecting).
  void ServicePending() {
    Accept();
    for (int i = 0; i < kPending; ++i) {
      std::uint8_t msg[8];
      ssize_t r;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (pending_[i] < 0) continue;
        r = recv(pending_[i], msg, sizeof msg, MSG_DONTWAIT);
        if (r < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) continue;
        if (r != 4 || msg[0] != 'H' || msg[1] != 'L') {
          ClosePendingLocked(i);
          continue;
        }
      }
      Promote(i, msg[2]);
    }
  }
  // A pending (accepted) connection said HELLO(slot): it becomes that peer's connection unless we already have one
  // that the lower slot opened.
  void Promote(int index, int peer) {
    std::lock_guard<std::mutex> lock(mutex_);
    const int fd = pending_[index];
    epoll_ctl(ep_, EPOLL_CTL_DEL, fd, nullptr);
    pending_[index] = -1;
    if (peer < 0 || peer >= kSlots || peer == slot_) {
      close(fd);
      return;
    }
    if (conn_[peer] >= 0) {
      // Both ends connected at once: keep the connection the lower slot opened. An old connection whose peer is
      // gone (the slot was bound again by a new endpoint) is replaced.
      pollfd p{conn_[peer], POLLRDHUP, 0};
      const bool alive = poll(&p, 1, 0) == 0 || !(p.revents & (POLLRDHUP | POLLHUP | POLLERR));
      const bool keep_existing = alive && conn_mine_[peer] && slot_ < peer;
      if (keep_existing) {
        close(fd);
        return;
      }
      DropLocked(peer);
    }
    conn_[peer] = fd;
    conn_mine_[peer] = false;
    Watch(fd, static_cast<std::uint32_t>(peer));
  }
  void DropLocked(int s) {
    if (conn_[s] < 0) return;
    epoll_ctl(ep_, EPOLL_CTL_DEL, conn_[s], nullptr);
    close(conn_[s]);
    conn_[s] = -1;
  }
  void ClosePendingLocked(int i) {
    epoll_ctl(ep_, EPOLL_CTL_DEL, pending_[i], nullptr);
    close(pending_[i]);
    pending_[i] = -1;
  }
  bool Accepts(const can_frame& f) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (n_filters_ == 0 || (f.can_id & CAN_ERR_FLAG)) return true;
    for (size_t i = 0; i < n_filters_; ++i)
      if ((f.can_id & filters_[i].mask) == (filters_[i].id & filters_[i].mask)) return true;
    return false;
  }
  static void ErrorFrame(can_frame& f, std::uint32_t cls, std::uint8_t d2, std::uint8_t d3) {
    std::memset(&f, 0, sizeof f);
    f.can_id = CAN_ERR_FLAG | cls;
    f.can_dlc = CAN_ERR_DLC;
    f.data[2] = d2;
    f.data[3] = d3;
  }

  std::string channel_, prefix_;
  int ep_ = -1, listen_ = -1, slot_ = -1;
  int conn_[kSlots];
  bool conn_mine_[kSlots] = {};
  int pending_[kPending];
  mutable std::mutex mutex_;
  BusCounters counters_;
  std::atomic<std::uint64_t> rx_{0}, rx_errors_{0}, bus_off_{0};
  std::array<Filter, 64> filters_{};
  size_t n_filters_ = 0;
  std::atomic<bool> error_reporting_{true};
  std::atomic<std::uint64_t> busoff_until_{0};
  bool restarted_pending_ = false;
  std::atomic<int> corrupt_every_{0};
  std::uint64_t sent_for_corruption_ = 0;
};

}  // namespace

std::unique_ptr<Bus> OpenUserBus(const std::string& channel, const std::string& prefix) {
  return std::make_unique<UserBus>(channel, prefix);
}

bool InjectUserBusOff(const std::string& channel, int duration_ms, const std::string& user_prefix) {
  UserBus bus(channel, user_prefix.empty() ? DefaultUserPrefix() : user_prefix);
  return bus.SendBusOff(static_cast<std::uint32_t>(duration_ms < 0 ? 0 : duration_ms));
}

void SetUserBusCorruptEvery(Bus& bus, int n) {
  if (auto* c = dynamic_cast<UserBusControl*>(&bus)) c->SetCorruptEvery(n);
}

}  // namespace alma::can
