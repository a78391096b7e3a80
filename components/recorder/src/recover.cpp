// Recovery of a cut file: every intact record of the data section is rewritten into a complete file.
#include "alma/recorder/mcap.hpp"

#include <unistd.h>

#include <cstdio>
#include <stdexcept>

namespace alma::recorder::mcap {

RecoverResult Recover(const std::string& input, const std::string& output, const WriterOptions& options) {
  RecoverResult result;
  const std::string tmp = output + ".recover-tmp";
  {
    MappedFile in(input);
    Writer writer;
    std::map<uint16_t, uint16_t> schema_map{{0, 0}}, channel_map;
    Visitor v;
    bool opened = false;
    auto open = [&] {
      if (!opened) writer.Open(tmp, options);
      opened = true;
    };
    v.schema = [&](const Schema& s) {
      open();
      schema_map[s.id] = writer.AddSchema(s.name, s.encoding, s.data);
    };
    v.channel = [&](const Channel& c) {
      open();
      channel_map[c.id] = writer.AddChannel(schema_map.at(c.schema_id), c.topic, c.message_encoding, c.metadata);
    };
    v.metadata = [&](const Metadata& md) {
      open();
      writer.AddMetadata(md);
    };
    v.message = [&](const Message& m) {
      Message copy = m;
      copy.channel_id = channel_map.at(m.channel_id);
      writer.Write(copy);
      ++result.messages;
    };
    try {
      result.input = Scan(in.Data(), in.Size(), v);
    } catch (...) {
      writer.Close();
      ::unlink(tmp.c_str());
      throw;
    }
    if (!result.input.header_ok) {
      throw std::runtime_error("cannot recover '" + input + "': " + result.input.error);
    }
    open();
    writer.Close();
  }
  if (std::rename(tmp.c_str(), output.c_str()) != 0) {
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot rename the recovered file to '" + output + "'");
  }
  return result;
}

}  // namespace alma::recorder::mcap
