#include "alma/can/config.hpp"

#include <yaml-cpp/yaml.h>

#include <map>
#include <set>
#include <stdexcept>

#include "alma/runtime/params.hpp"

namespace alma::can {

bool CanConfig::Find(const std::string& joint, int& bus, int& actuator) const {
  for (size_t b = 0; b < buses.size(); ++b)
    for (size_t a = 0; a < buses[b].actuators.size(); ++a)
      if (buses[b].actuators[a].joint == joint) {
        bus = static_cast<int>(b);
        actuator = static_cast<int>(a);
        return true;
      }
  return false;
}

size_t CanConfig::NumActuators() const {
  size_t n = 0;
  for (const auto& b : buses) n += b.actuators.size();
  return n;
}

namespace {

runtime::ParamSchema TopSchema() {
  runtime::ParamSchema s;
  s.Double("cycle_hz").Default(1000.0).Range(1.0, 10000.0).Doc("control cycle (bus load arithmetic)");
  return s;
}
runtime::ParamSchema BusSchema() {
  runtime::ParamSchema s;
  s.String("name").Required().Doc("bus name");
  s.String("interface").Required().Doc("socketcan:<ifname> or user:<channel>");
  s.Int("bitrate").Default(1000000).Range(10000, 1000000).Doc("bit/s (classic CAN)");
  return s;
}
runtime::ParamSchema ActuatorSchema() {
  runtime::ParamSchema s;
  s.String("joint").Required().Doc("joint name (docs/notation.md)");
  s.Int("node").Required().Range(1, kMaxNodeId).Doc("node id on its bus");
  s.Double("q_min").Default(-12.5).Range(-1000, 1000);
  s.Double("q_max").Default(12.5).Range(-1000, 1000);
  s.Double("qd_max").Default(45.0).Range(1e-3, 1000);
  s.Double("kp_max").Default(500.0).Range(1e-3, 1e5);
  s.Double("kd_max").Default(5.0).Range(1e-3, 1e4);
  s.Double("tau_max").Default(18.0).Range(1e-3, 1e4);
  s.Double("inertia").Default(0.05).Range(1e-6, 100).Doc("emulator: rotor-side inertia, kg m^2");
  s.Double("damping").Default(0.1).Range(0, 100).Doc("emulator: viscous friction, N m s / rad");
  s.Double("watchdog_ms").Default(50.0).Range(1, 10000).Doc("no COMMAND this long -> damping");
  s.Double("damping_kd").Default(2.0).Range(0, 1000).Doc("actuator-side damping gain of its watchdog");
  s.Int("temperature_c").Default(35).Range(-40, 215).Doc("emulator: reported temperature");
  return s;
}

// The schema validates scalar keys; a nested list is taken out before and checked here.
YAML::Node Without(const YAML::Node& map, const std::string& key) {
  YAML::Node copy(YAML::NodeType::Map);
  for (const auto& kv : map)
    if (kv.first.as<std::string>() != key) copy[kv.first] = kv.second;
  return copy;
}
std::string At(const std::string& source, const YAML::Node& n) {
  const auto m = n.Mark();
  return m.line < 0 ? source : source + ":" + std::to_string(m.line + 1);
}

}  // namespace

CanConfig ParseCanConfig(const YAML::Node& root, const std::string& source) {
  std::vector<std::string> problems;
  auto collect = [&](const runtime::ParamSchema& schema, const YAML::Node& node, const std::string& prefix) {
    try {
      return schema.Validate(node, source, prefix);
    } catch (const runtime::ParamError& e) {
      problems.insert(problems.end(), e.Problems().begin(), e.Problems().end());
    }
    return runtime::Params{};
  };
  if (!root.IsMap()) throw runtime::ParamError(source, {source + ": expected a map with 'buses'"});
  CanConfig c;
  c.source = source;
  const runtime::Params top = collect(TopSchema(), Without(root, "buses"), "");
  if (top.Has("cycle_hz")) c.cycle_hz = top.Get<double>("cycle_hz");
  const YAML::Node buses = root["buses"];
  if (!buses || !buses.IsSequence() || buses.size() == 0) {
    problems.push_back(source + ": key 'buses': expected a non-empty list of buses");
    throw runtime::ParamError(source, problems);
  }
  std::set<std::string> bus_names, interfaces, joints;
  for (size_t b = 0; b < buses.size(); ++b) {
    const std::string bp = "buses[" + std::to_string(b) + "].";
    const YAML::Node bn = buses[b];
    if (!bn.IsMap()) {
      problems.push_back(At(source, bn) + ": key '" + bp.substr(0, bp.size() - 1) + "': expected a map");
      continue;
    }
    const runtime::Params bpar = collect(BusSchema(), Without(bn, "actuators"), bp);
    BusConfig bus;
    if (bpar.Has("name")) {
      bus.name = bpar.Get<std::string>("name");
      bus.interface = bpar.Get<std::string>("interface");
      bus.bitrate = bpar.Get<int>("bitrate");
      if (!bus_names.insert(bus.name).second)
        problems.push_back(At(source, bn) + ": key '" + bp + "name': bus name '" + bus.name + "' is used twice");
      if (!interfaces.insert(bus.interface).second)
        problems.push_back(At(source, bn) + ": key '" + bp + "interface': '" + bus.interface + "' is used by two buses");
      if (bus.interface.rfind("user:", 0) != 0 && bus.interface.rfind("socketcan:", 0) != 0)
        problems.push_back(At(source, bn) + ": key '" + bp + "interface': expected socketcan:<ifname> or user:<channel>, got '" +
                           bus.interface + "'");
    }
    const YAML::Node acts = bn["actuators"];
    if (!acts || !acts.IsSequence() || acts.size() == 0) {
      problems.push_back(At(source, bn) + ": key '" + bp + "actuators': expected a non-empty list of actuators");
      continue;
    }
    std::set<int> nodes;
    for (size_t a = 0; a < acts.size(); ++a) {
      const std::string ap = bp + "actuators[" + std::to_string(a) + "].";
      const runtime::Params p = collect(ActuatorSchema(), acts[a], ap);
      if (!p.Has("joint")) continue;
      ActuatorConfig ac;
      ac.joint = p.Get<std::string>("joint");
      ac.node = p.Get<int>("node");
      ac.scaling.q_min = p.Get<double>("q_min");
      ac.scaling.q_max = p.Get<double>("q_max");
      ac.scaling.qd_max = p.Get<double>("qd_max");
      ac.scaling.kp_max = p.Get<double>("kp_max");
      ac.scaling.kd_max = p.Get<double>("kd_max");
      ac.scaling.tau_max = p.Get<double>("tau_max");
      ac.inertia = p.Get<double>("inertia");
      ac.damping = p.Get<double>("damping");
      ac.watchdog_ms = p.Get<double>("watchdog_ms");
      ac.damping_kd = p.Get<double>("damping_kd");
      ac.temperature_c = p.Get<int>("temperature_c");
      const std::string where = At(source, acts[a]);
      if (!(ac.scaling.q_min < ac.scaling.q_max))
        problems.push_back(where + ": key '" + ap + "q_min': must be below q_max");
      if (!nodes.insert(ac.node).second)
        problems.push_back(where + ": key '" + ap + "node': node id " + std::to_string(ac.node) + " is used twice on bus '" +
                           bus.name + "'");
      if (!joints.insert(ac.joint).second)
        problems.push_back(where + ": key '" + ap + "joint': joint '" + ac.joint + "' has two actuators");
      bus.actuators.push_back(ac);
    }
    c.buses.push_back(bus);
  }
  if (!problems.empty()) throw runtime::ParamError(source, problems);
  return c;
}

CanConfig LoadCanConfig(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw std::runtime_error("CAN config '" + path + "' cannot be read");
  } catch (const YAML::Exception& e) {
    throw std::runtime_error("CAN config '" + path + "': " + e.what());
  }
  return ParseCanConfig(root, path);
}

int WorstCaseFrameBits(int bytes) { return 8 * bytes + 47 + (34 + 8 * bytes - 1) / 4; }

std::vector<BusLoad> ComputeBusLoad(const CanConfig& config) {
  std::vector<BusLoad> out;
  for (const BusConfig& b : config.buses) {
    BusLoad l;
    l.name = b.name;
    const int n = static_cast<int>(b.actuators.size());
    l.frames_per_cycle = 2 * n;
    l.bits_per_cycle = n * (WorstCaseFrameBits(8) + WorstCaseFrameBits(7));
    l.load = l.bits_per_cycle * config.cycle_hz / b.bitrate;
    out.push_back(l);
  }
  return out;
}

}  // namespace alma::can
