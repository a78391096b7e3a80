#pragma once
// Typed subscription with a latest-value cache and an optional callback.
//   Subscription<alma::msg::JointState> sub(participant, "/alma/joint_state", QosProfile::kSensor);
//   alma::msg::JointState js; if (sub.Latest(js)) { ... }            // poll from a control loop
//   Subscription<JointState> sub2(p, "/alma/joint_state", QosProfile::kSensor, [](const JointState& m) {...});
// The callback runs on the DDS receive thread: keep it short and non-blocking. The cache is guarded by one
// mutex, held only for the copy of one sample.
#include "alma/runtime/endpoint.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>

namespace alma::runtime {

template <class T>
class Subscription {
 public:
  using Callback = std::function<void(const T&)>;

  Subscription(Participant& participant, const std::string& topic, QosProfile qos, Callback callback = {})
      : callback_(std::move(callback)),
        handle_(participant, topic, MessageTraits<T>::Support(), qos, &Subscription::Sink, this) {}

  /// Copies the newest sample into `out`; false (and `out` untouched) before the first sample.
  bool Latest(T& out) const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (count_ == 0) return false;
    out = latest_;
    return true;
  }
  /// Samples received so far.
  uint64_t Count() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return count_;
  }
  /// Steady-clock time (ns) of the newest sample's arrival; 0 before the first.
  uint64_t LastArrivalNs() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_arrival_ns_;
  }
  /// Blocks until at least `count` samples arrived or `timeout` passed (tests and start-up, not control loops).
  bool WaitForCount(uint64_t count, std::chrono::milliseconds timeout) const {
    std::unique_lock<std::mutex> lock(mutex_);
    return arrived_.wait_for(lock, timeout, [&] { return count_ >= count; });
  }
  size_t MatchedPublishers() const { return handle_.MatchedWriters(); }
  const std::string& Topic() const { return handle_.Topic(); }

 private:
  static void Sink(void* context, const void* sample) {
    auto* self = static_cast<Subscription*>(context);
    const T& message = *static_cast<const T*>(sample);
    {
      std::lock_guard<std::mutex> lock(self->mutex_);
      self->latest_ = message;
      ++self->count_;
      self->last_arrival_ns_ = static_cast<uint64_t>(
          std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
              .count());
    }
    self->arrived_.notify_all();
    if (self->callback_) self->callback_(message);
  }

  Callback callback_;
  mutable std::mutex mutex_;
  mutable std::condition_variable arrived_;
  T latest_{};
  uint64_t count_ = 0;
  uint64_t last_arrival_ns_ = 0;
  detail::ReaderHandle handle_;  // last: destroyed first, so no Sink runs on a half-destroyed object
};

}  // namespace alma::runtime
