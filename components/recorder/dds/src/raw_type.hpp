#pragma once
// Private: Fast DDS types that carry a serialized payload unchanged (encapsulation header + CDR body), registered
// under any type name. RawType (player): samples are std::vector<uint8_t>. ArenaRawType (recorder): taking a
// sample appends its payload to a caller-owned byte arena, so the recorder's take loop allocates nothing once the
// arena has grown to its largest batch.
#include <fastdds/dds/topic/TopicDataType.hpp>

#include <cstring>
#include <string>
#include <vector>

namespace alma::recorder::detail {

using RawSample = std::vector<uint8_t>;

class RawType : public eprosima::fastdds::dds::TopicDataType {
 public:
  RawType(const std::string& name, uint32_t max_size) {
    setName(name.c_str());
    m_typeSize = max_size;
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    const auto* sample = static_cast<const RawSample*>(data);
    if (sample->size() < 4 || sample->size() > payload->max_size) return false;
    std::memcpy(payload->data, sample->data(), sample->size());
    payload->length = static_cast<uint32_t>(sample->size());
    payload->encapsulation = (*sample)[1] == 0 ? CDR_BE : CDR_LE;
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    auto* sample = static_cast<RawSample*>(data);
    sample->assign(payload->data, payload->data + payload->length);
    return true;
  }
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<uint32_t>(static_cast<const RawSample*>(data)->size()); };
  }
  void* createData() override { return new RawSample(); }
  void deleteData(void* data) override { delete static_cast<RawSample*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

/// A taken sample of ArenaRawType: [offset, offset + size) of *arena (set arena before each take).
struct ArenaSample {
  std::vector<uint8_t>* arena = nullptr;
  size_t offset = 0;
  size_t size = 0;
};

class ArenaRawType : public eprosima::fastdds::dds::TopicDataType {
 public:
  ArenaRawType(const std::string& name, uint32_t max_size) {
    setName(name.c_str());
    m_typeSize = max_size;
    m_isGetKeyDefined = false;
  }
  bool serialize(void*, eprosima::fastrtps::rtps::SerializedPayload_t*) override { return false; }  // read only
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    auto* sample = static_cast<ArenaSample*>(data);
    if (sample->arena == nullptr) return false;
    sample->offset = sample->arena->size();
    sample->size = payload->length;
    sample->arena->insert(sample->arena->end(), payload->data, payload->data + payload->length);
    return true;
  }
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<uint32_t>(static_cast<const ArenaSample*>(data)->size); };
  }
  void* createData() override { return new ArenaSample(); }
  void deleteData(void* data) override { delete static_cast<ArenaSample*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

}  // namespace alma::recorder::detail
