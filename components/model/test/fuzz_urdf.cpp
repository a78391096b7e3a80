// Fuzz target: URDF text -> alma::model::Model (urdfdom parsing plus our tree/inertia/limit checks).
// ModelError and other std::exception are clear errors; crashes, sanitizer reports and hangs are findings.
#include "alma/model/model.hpp"

#include <console_bridge/console.h>

#include <cstdint>
#include <exception>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = [] {
    console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);  // urdfdom's parse messages
    return true;
  }();
  (void)quiet;
  const std::string xml(reinterpret_cast<const char*>(data), size);
  for (const bool floating : {true, false}) {
    try {
      alma::model::ModelOptions options;
      options.floating_base = floating;
      const alma::model::Model model = alma::model::Model::FromUrdfString(xml, options);
      (void)model.nv();
    } catch (const std::exception&) {
    }
  }
  return 0;
}
