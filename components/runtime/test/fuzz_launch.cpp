// Fuzz target: YAML launch files and component parameters (outside input: files written by users).
// The input is parsed twice: as a launch file (LoadLaunchFile with the demo component types; it references
// params_file relative to itself, so the input is written to a private temporary file), and as the params of a
// schema with every parameter type. Clear errors (ParamError, YAML errors, std::exception) are fine; crashes,
// sanitizer reports and hangs are findings.
#include "alma/runtime/demo_components.hpp"
#include "alma/runtime/launch.hpp"
#include "alma/runtime/params.hpp"
#include "alma/runtime/registry.hpp"

#include <yaml-cpp/yaml.h>

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <exception>
#include <fstream>
#include <string>

namespace {

const alma::runtime::ComponentRegistry& Registry() {
  static alma::runtime::ComponentRegistry registry = [] {
    alma::runtime::ComponentRegistry r;
    alma::runtime::demo::RegisterDemoComponents(r);
    return r;
  }();
  return registry;
}

const alma::runtime::ParamSchema& Schema() {
  static alma::runtime::ParamSchema schema = [] {
    alma::runtime::ParamSchema s;
    s.Bool("enabled").Default(true);
    s.Int("count").Range(0, 100).Default(3);
    s.Double("rate_hz").Range(1, 5000).Required();
    s.String("mode").OneOf({"sim", "can"}).Default("sim");
    s.IntList("ids").Default(alma::runtime::ParamValue(std::vector<int64_t>{}));
    s.DoubleList("kd").Size(3).Range(0, 50).Default(alma::runtime::ParamValue(std::vector<double>{1, 2, 3}));
    s.StringList("names").Default(alma::runtime::ParamValue(std::vector<std::string>{}));
    s.Double("nested.gain").Min(0).Default(1.0);
    return s;
  }();
  return schema;
}

const std::string& TempPath() {
  static const std::string path = "/tmp/alma_fuzz_launch_" + std::to_string(::getpid()) + ".yaml";
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const YAML::Node node = YAML::Load(text);
    const alma::runtime::Params p = Schema().Validate(node, "fuzz.yaml");
    (void)p.Get<double>("rate_hz");
  } catch (const std::exception&) {
  }
  {
    std::ofstream(TempPath(), std::ios::binary | std::ios::trunc) << text;
  }
  try {
    const alma::runtime::LaunchFile launch = alma::runtime::LoadLaunchFile(TempPath(), Registry());
    (void)launch.processes.size();
  } catch (const std::exception&) {
  }
  std::remove(TempPath().c_str());
  return 0;
}
