#pragma once
// Type-erased DDS writer/reader handles behind Publisher<T> and Subscription<T> (no Fast DDS types here).
#include "alma/runtime/message_traits.hpp"
#include "alma/runtime/participant.hpp"
#include "alma/runtime/qos.hpp"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace alma::runtime::detail {

struct WriterImpl;
struct ReaderImpl;

class WriterHandle {
 public:
  WriterHandle(Participant& participant, const std::string& topic, const TypeSupport& type, QosProfile qos);
  ~WriterHandle();
  WriterHandle(const WriterHandle&) = delete;
  WriterHandle& operator=(const WriterHandle&) = delete;
  /// Non-blocking write of one sample of the handle's type; false when DDS refused it.
  bool Write(const void* sample);
  size_t MatchedReaders() const;
  const std::string& Topic() const;

 private:
  std::unique_ptr<WriterImpl> impl_;
};

/// Called on the DDS receive thread with every valid sample taken; `sample` is only valid during the call.
using SampleSink = void (*)(void* context, const void* sample);

class ReaderHandle {
 public:
  ReaderHandle(Participant& participant, const std::string& topic, const TypeSupport& type, QosProfile qos,
               SampleSink sink, void* context);
  ~ReaderHandle();  ///< after return no sink call is running or will start
  ReaderHandle(const ReaderHandle&) = delete;
  ReaderHandle& operator=(const ReaderHandle&) = delete;
  size_t MatchedWriters() const;
  const std::string& Topic() const;

 private:
  std::unique_ptr<ReaderImpl> impl_;
};

}  // namespace alma::runtime::detail
