// Fuzz target: the MCAP reader (Scan) and the summary on arbitrary bytes. It must never crash, hang or read out
// of bounds; whatever it delivers must come from intact records.
#include "alma/recorder/mcap.hpp"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace mcap = alma::recorder::mcap;
  size_t bytes = 0;
  mcap::Visitor v;
  v.schema = [&](const mcap::Schema& s) { bytes += s.data.size(); };
  v.channel = [&](const mcap::Channel& c) { bytes += c.topic.size(); };
  v.message = [&](const mcap::Message& m) {
    for (size_t i = 0; i < m.size; ++i) bytes += m.data[i];  // touches every delivered byte
  };
  const mcap::ScanResult r = mcap::Scan(data, size, v);
  if (r.valid_end > size) __builtin_trap();
  return bytes == 0xFFFFFFFFFFFFFFFFull ? 1 : 0;
}
