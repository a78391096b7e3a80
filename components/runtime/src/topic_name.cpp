// ROS 2 topic name rules (fully qualified names).
#include "alma/runtime/topic_name.hpp"

#include <cctype>
#include <stdexcept>

namespace alma::runtime {

std::string TopicNameError(const std::string& name) {
  if (name.empty()) return "must not be empty";
  if (name[0] != '/') return "must be fully qualified (start with '/')";
  if (name.size() > 1 && name.back() == '/') return "must not end with '/'";
  if (name == "/") return "must name a topic, not the root namespace";
  for (size_t i = 0; i < name.size(); ++i) {
    const char c = name[i];
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '/')) {
      return std::string("character '") + c + "' at position " + std::to_string(i) +
             " is not allowed (only letters, digits, '_' and '/')";
    }
    if (c == '/' && i + 1 < name.size() && name[i + 1] == '/') return "must not contain '//'";
    if (c == '_' && i + 1 < name.size() && name[i + 1] == '_') return "must not contain '__'";
    if (c == '/' && i + 1 < name.size() && std::isdigit(static_cast<unsigned char>(name[i + 1]))) {
      return "a token must not start with a digit (position " + std::to_string(i + 1) + ")";
    }
  }
  return {};
}

std::string ExpandTopicName(const std::string& name, const std::string& node_name) {
  std::string expanded = name;
  if (!name.empty() && name[0] == '~') {
    if (node_name.empty()) throw std::invalid_argument("invalid topic name '" + name + "': '~' needs a component name");
    if (name.size() > 1 && name[1] != '/') {
      throw std::invalid_argument("invalid topic name '" + name + "': '~' must be followed by '/'");
    }
    expanded = "/" + node_name + name.substr(1);
  } else if (!name.empty() && name[0] != '/') {
    expanded = "/" + name;
  }
  const std::string error = TopicNameError(expanded);
  if (!error.empty()) throw std::invalid_argument("invalid topic name '" + name + "': " + error);
  return expanded;
}

}  // namespace alma::runtime
