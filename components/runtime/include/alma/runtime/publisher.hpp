#pragma once
// Typed publisher: Publisher<alma::msg::JointState> pub(participant, "/alma/joint_state", QosProfile::kSensor);
// Publish() never blocks and never allocates for bounded (plain) types; it returns false if DDS refused the
// sample (callers in real-time loops count it, they do not throw).
#include "alma/runtime/endpoint.hpp"

namespace alma::runtime {

template <class T>
class Publisher {
 public:
  Publisher(Participant& participant, const std::string& topic, QosProfile qos)
      : handle_(participant, topic, MessageTraits<T>::Support(), qos) {}

  bool Publish(const T& message) { return handle_.Write(&message); }
  /// Number of matched subscriptions (for tests and start-up checks).
  size_t MatchedSubscriptions() const { return handle_.MatchedReaders(); }
  const std::string& Topic() const { return handle_.Topic(); }

 private:
  detail::WriterHandle handle_;
};

}  // namespace alma::runtime
