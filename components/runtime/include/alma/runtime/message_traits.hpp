#pragma once
// Binds a generated alma::msg type to its Fast DDS type support without including Fast DDS headers here.
// Every message of idl/ is declared in alma/runtime/messages.hpp.
#include <string>

namespace eprosima::fastdds::dds {
class TopicDataType;
}

namespace alma::runtime {

struct TypeSupport {
  const char* type_name;                                ///< DDS type name, e.g. "alma::msg::JointState"
  eprosima::fastdds::dds::TopicDataType* (*create)();  ///< new PubSubType (owned by the caller)
};

/// Specialized for each message type by ALMA_DECLARE_MESSAGE (declaration) and ALMA_DEFINE_MESSAGE (definition,
/// in a .cpp that includes the PubSubTypes header).
template <class T>
struct MessageTraits;

}  // namespace alma::runtime

#define ALMA_DECLARE_MESSAGE(T)                   \
  template <>                                     \
  struct alma::runtime::MessageTraits<T> {        \
    static const ::alma::runtime::TypeSupport& Support(); \
  }
