#pragma once
// Run-time table of every message type (for `alma topic echo/hz` and tests): type support plus a JSON printer.
#include "alma/runtime/endpoint.hpp"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace alma::runtime {

struct MessageInfo {
  std::string type_name;                             ///< "alma::msg::JointState"
  const TypeSupport* support;
  std::string (*to_json)(const void* sample, int indent);  ///< indent < 0: one line
};

const std::vector<MessageInfo>& AllMessages();
/// By DDS type name ("alma::msg::JointState") or short name ("JointState"); null when unknown.
const MessageInfo* FindMessage(const std::string& name);

/// A subscription to a topic whose type is known only at run time.
class GenericSubscription {
 public:
  using Callback = std::function<void(const void* sample)>;
  GenericSubscription(Participant& participant, const std::string& topic, const MessageInfo& info, QosProfile qos,
                      Callback callback);
  size_t MatchedPublishers() const { return handle_->MatchedWriters(); }

 private:
  static void Sink(void* context, const void* sample);
  Callback callback_;
  std::unique_ptr<detail::ReaderHandle> handle_;
};

}  // namespace alma::runtime
