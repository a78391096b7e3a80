#pragma once
// Typed subscription with a latest-value cache and an optional callback.
//   Subscription<alma::msg::JointState> sub(participant, "/alma/joint_state", QosProfile::kSensor);
//   alma::msg::JointState js; if (sub.Latest(js)) { ... }            // poll from a control loop
//   Subscription<JointState> sub2(p, "/alma/joint_state", QosProfile::kSensor, [](const JointState& m) {...});
// The callback runs on the DDS receive thread: keep it short and non-blocking. The cache is a triple buffer:
// the DDS thread (the one writer; Fast DDS serializes a reader's listener calls) fills a back slot and publishes
// it with one atomic exchange, Latest() takes the newest slot with another, so a real-time reader never waits for
// the DDS thread (no lock shared with it; readers only serialize among themselves).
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
    std::lock_guard<std::mutex> lock(reader_mutex_);  // readers only: the DDS thread never takes it
    if (count_.load(std::memory_order_acquire) == 0) return false;
    if (middle_.load(std::memory_order_acquire) & kFresh) {
      front_ = static_cast<uint8_t>(middle_.exchange(front_, std::memory_order_acq_rel) & kIndex);
    }
    out = slots_[front_];
    return true;
  }
  /// Samples received so far.
  uint64_t Count() const { return count_.load(std::memory_order_acquire); }
  /// Steady-clock time (ns) of the newest sample's arrival; 0 before the first.
  uint64_t LastArrivalNs() const { return last_arrival_ns_.load(std::memory_order_acquire); }
  /// Blocks until at least `count` samples arrived or `timeout` passed (tests and start-up, not control loops).
  bool WaitForCount(uint64_t count, std::chrono::milliseconds timeout) const {
    std::unique_lock<std::mutex> lock(wait_mutex_);
    return arrived_.wait_for(lock, timeout, [&] { return count_.load(std::memory_order_acquire) >= count; });
  }
  size_t MatchedPublishers() const { return handle_.MatchedWriters(); }
  const std::string& Topic() const { return handle_.Topic(); }

 private:
  static void Sink(void* context, const void* sample) {
    auto* self = static_cast<Subscription*>(context);
    const T& message = *static_cast<const T*>(sample);
    self->slots_[self->back_] = message;  // the back slot belongs to this (writer) thread
    self->back_ = static_cast<uint8_t>(
        self->middle_.exchange(static_cast<uint8_t>(self->back_ | kFresh), std::memory_order_acq_rel) & kIndex);
    self->last_arrival_ns_.store(static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                     std::chrono::steady_clock::now().time_since_epoch()).count()),
                                 std::memory_order_release);
    self->count_.fetch_add(1, std::memory_order_acq_rel);
    { std::lock_guard<std::mutex> lock(self->wait_mutex_); }  // orders the count with a waiter's predicate check
    self->arrived_.notify_all();
    if (self->callback_) self->callback_(message);
  }

  static constexpr uint8_t kIndex = 3, kFresh = 4;
  Callback callback_;
  mutable std::mutex reader_mutex_;  // Latest() callers among themselves
  mutable std::mutex wait_mutex_;    // WaitForCount() only
  mutable std::condition_variable arrived_;
  mutable T slots_[3] = {};           // front (reader), middle (exchanged), back (writer)
  mutable std::atomic<uint8_t> middle_{1};
  mutable uint8_t front_ = 0;
  uint8_t back_ = 2;
  std::atomic<uint64_t> count_{0};
  std::atomic<uint64_t> last_arrival_ns_{0};
  detail::ReaderHandle handle_;  // last: destroyed first, so no Sink runs on a half-destroyed object
};

}  // namespace alma::runtime
