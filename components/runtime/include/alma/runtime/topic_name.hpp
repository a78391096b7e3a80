#pragma once
// Topic names follow the ROS 2 naming rules (design article "Topic and Service name mapping"):
// non-empty; only [A-Za-z0-9_/~{}]; no "//" and no "__"; must not end with '/'; a token must not start with a digit;
// '~' only as the first character followed by '/' or nothing. The runtime accepts only fully qualified names
// (starting with '/', after expansion of a relative name under "/"). The DDS topic name is the ROS name itself.
#include <string>

namespace alma::runtime {

/// Returns an empty string when `name` is a valid fully qualified topic name, else why it is not.
std::string TopicNameError(const std::string& name);

/// Expands a relative name ("joint_state" -> "/joint_state", "~/x" -> "/<node>/x") and validates it;
/// throws std::invalid_argument("invalid topic name '...': <reason>") otherwise.
std::string ExpandTopicName(const std::string& name, const std::string& node_name = "");

}  // namespace alma::runtime
