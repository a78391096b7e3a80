#include "alma/planner/scenario.hpp"

#include "alma/paths/data_dir.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace alma::planner {
namespace fs = std::filesystem;
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// A YAML map with its key path; every read key is recorded so that unknown keys are errors.
class MapReader {
 public:
  MapReader(YAML::Node node, std::string path, const std::string& file) : node_(node), path_(std::move(path)), file_(file) {
    if (!node_.IsMap()) Fail("", "expected a map");
  }
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const {
    throw ScenarioError(file_ + ": " + Path(key) + ": " + what);
  }
  std::string Path(const std::string& key) const {
    if (key.empty()) return path_.empty() ? std::string("<root>") : path_;
    return path_.empty() ? key : path_ + "." + key;
  }
  bool Has(const std::string& key) const { return static_cast<bool>(node_[key]); }
  YAML::Node Raw(const std::string& key) {
    used_.insert(key);
    return node_[key];
  }
  double Number(const std::string& key, double fallback, double lo = -kInf, double hi = kInf, bool required = false) {
    YAML::Node n = Raw(key);
    if (!n) {
      if (required) Fail(key, "missing required key (a number)");
      return fallback;
    }
    double value = 0;
    try {
      value = n.as<double>();
    } catch (const YAML::Exception&) {
      Fail(key, "expected a number, got '" + Scalar(n) + "'");
    }
    if (!(value >= lo && value <= hi)) {
      std::ostringstream s;
      s << "value " << value << " out of range [" << lo << ", " << hi << "]";
      Fail(key, s.str());
    }
    return value;
  }
  int Integer(const std::string& key, int fallback, int lo, int hi) {
    YAML::Node n = Raw(key);
    if (!n) return fallback;
    int value = 0;
    try {
      value = n.as<int>();
    } catch (const YAML::Exception&) {
      Fail(key, "expected an integer, got '" + Scalar(n) + "'");
    }
    if (value < lo || value > hi)
      Fail(key, "value " + std::to_string(value) + " out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return value;
  }
  std::string String(const std::string& key, const std::string& fallback, bool required = false) {
    YAML::Node n = Raw(key);
    if (!n) {
      if (required) Fail(key, "missing required key (a string)");
      return fallback;
    }
    if (!n.IsScalar()) Fail(key, "expected a string");
    return n.as<std::string>();
  }
  bool Bool(const std::string& key, bool fallback) {
    YAML::Node n = Raw(key);
    if (!n) return fallback;
    try {
      return n.as<bool>();
    } catch (const YAML::Exception&) {
      Fail(key, "expected true or false, got '" + Scalar(n) + "'");
    }
  }
  Eigen::VectorXd Vector(const std::string& key, const Eigen::VectorXd& fallback, int size, bool required = false) {
    YAML::Node n = Raw(key);
    if (!n) {
      if (required) Fail(key, "missing required key (a list of " + std::to_string(size) + " numbers)");
      return fallback;
    }
    if (n.IsScalar() && size == 1) n = YAML::Load("[" + n.as<std::string>() + "]");
    if (!n.IsSequence()) Fail(key, "expected a list of numbers");
    if (size >= 0 && static_cast<int>(n.size()) != size)
      Fail(key, "expected " + std::to_string(size) + " numbers, got " + std::to_string(n.size()));
    Eigen::VectorXd v(n.size());
    for (size_t i = 0; i < n.size(); ++i) {
      try {
        v[i] = n[i].as<double>();
      } catch (const YAML::Exception&) {
        Fail(key + "[" + std::to_string(i) + "]", "expected a number");
      }
      if (!std::isfinite(v[i])) Fail(key + "[" + std::to_string(i) + "]", "expected a finite number");
    }
    return v;
  }
  Eigen::Vector3d Vec3(const std::string& key, const Eigen::Vector3d& fallback) { return Vector(key, fallback, 3); }
  std::vector<std::string> Strings(const std::string& key, const std::vector<std::string>& fallback) {
    YAML::Node n = Raw(key);
    if (!n) return fallback;
    if (!n.IsSequence()) Fail(key, "expected a list of names");
    std::vector<std::string> out;
    for (const auto& e : n) out.push_back(e.as<std::string>());
    return out;
  }
  MapReader Child(const std::string& key) {
    YAML::Node n = Raw(key);
    if (!n) return MapReader(YAML::Node(YAML::NodeType::Map), Path(key), file_);
    return MapReader(n, Path(key), file_);
  }
  /// Unknown keys are errors.
  void Finish(const std::vector<std::string>& extra_allowed = {}) const {
    for (const auto& kv : node_) {
      const std::string key = kv.first.as<std::string>();
      if (!used_.count(key) && std::find(extra_allowed.begin(), extra_allowed.end(), key) == extra_allowed.end())
        Fail(key, "unknown key");
    }
  }
  static std::string Scalar(const YAML::Node& n) { return n.IsScalar() ? n.as<std::string>() : std::string("<non-scalar>"); }

 private:
  YAML::Node node_;
  std::string path_;
  const std::string& file_;
  std::set<std::string> used_;
};

ObjectConfig ReadObject(MapReader r) {
  ObjectConfig o;
  o.id = r.String("id", "", true);
  const std::string kind = r.String("kind", "", true);
  if (kind == "door") o.kind = ObjectKind::kDoor;
  else if (kind == "ball") o.kind = ObjectKind::kBall;
  else if (kind == "box") o.kind = ObjectKind::kBox;
  else r.Fail("kind", "unknown object kind '" + kind + "' (known: door, ball, box)");
  const int n = o.Dofs();
  const double mass = r.Number("mass", 0, -kInf, kInf, true);
  if (!(mass > 0)) r.Fail("mass", "must be > 0 (got " + std::to_string(mass) + ")");
  switch (o.kind) {
    case ObjectKind::kDoor: {
      DoorParameters& d = o.door;
      d.mass = mass;
      d.hinge_position = r.Vec3("hinge_position", d.hinge_position);
      d.yaw = r.Number("yaw", d.yaw, -10, 10);
      d.width = r.Number("width", d.width, 1e-3, 10);
      d.height = r.Number("height", d.height, 1e-3, 10);
      d.thickness = r.Number("thickness", d.thickness, 1e-3, 1);
      d.stiffness = r.Number("stiffness", d.stiffness, 0, 1e4);
      d.damping = r.Number("damping", d.damping, 0, 1e4);
      d.rest_angle = r.Number("rest_angle", d.rest_angle, -3.2, 3.2);
      d.frame_margin = r.Number("frame_margin", d.frame_margin, 0, 1);
      r.Number("friction", 0, 0, 1e3);   // Coulomb hinge friction: simulated only (docs/scenarios.md)
      r.Vector("range", Eigen::Vector2d(-2, 2), 2);  // hinge range: simulated only
      break;
    }
    case ObjectKind::kBall: {
      o.ball.mass = mass;
      o.ball.radius = r.Number("radius", o.ball.radius, 1e-3, 1);
      r.Number("restitution", 0.5, 0, 1);  // simulated only
      break;
    }
    case ObjectKind::kBox: {
      o.box.mass = mass;
      o.box.size = r.Vec3("size", o.box.size);
      if ((o.box.size.array() <= 0).any()) r.Fail("size", "all sizes must be > 0");
      o.box.friction = r.Number("friction", o.box.friction, 0, 2);
      o.box.push_normal_yaw = r.Number("push_normal_yaw", o.box.push_normal_yaw, -10, 10);
      break;
    }
  }
  o.initial_position = r.Vector("initial", Eigen::VectorXd::Zero(n), n);
  o.initial_velocity = r.Vector("initial_velocity", Eigen::VectorXd::Zero(n), n);
  o.target_position = r.Vector("target", o.initial_position, n);
  o.target_velocity = r.Vector("target_velocity", Eigen::VectorXd::Zero(n), n);
  o.position_weight = r.Number("position_weight", o.position_weight, 0, 1e8);
  o.velocity_weight = r.Number("velocity_weight", o.velocity_weight, 0, 1e8);
  o.target_speed = r.Number("target_speed", o.target_speed, 0, 100);
  o.target_settle_time = r.Number("target_settle_time", o.target_settle_time, 0, 100);
  o.target_start_time = r.Number("target_start_time", o.target_start_time, 0, 1e4);
  o.rest_weight = r.Number("rest_weight", o.rest_weight, -1, 1e8);
  o.slack_weight = r.Number("slack_weight", o.slack_weight, -1, 1e12);
  o.landing_weight = r.Number("landing_weight", o.landing_weight, 0, 1e8);
  if (o.landing_weight > 0 && o.kind != ObjectKind::kBall) r.Fail("landing_weight", "only balls have a landing point");
  o.landing_time = r.Number("landing_time", o.landing_time, 0, 1e4);
  if (o.landing_time > 0 && o.kind != ObjectKind::kBall) r.Fail("landing_time", "only balls have a landing point");
  o.attached_to = r.String("attached_to", "");
  o.release_gap = r.Number("release_gap", o.release_gap, 0, 10);
  if (o.release_gap > 0 && o.kind != ObjectKind::kBall) r.Fail("release_gap", "only balls are released");
  if (!o.attached_to.empty() && o.kind != ObjectKind::kBall) r.Fail("attached_to", "only balls can start attached to a contact frame");
  r.Finish();
  return o;
}

void ReadWeights(MapReader r, CostWeights& w) {
  const Eigen::VectorXd alpha = r.Vector("alpha", Eigen::Vector3d(w.alpha[0], w.alpha[1], w.alpha[2]), 3);
  for (int i = 0; i < 3; ++i) {
    if (alpha[i] < 0 || alpha[i] > 1) r.Fail("alpha", "task modes alpha1..3 must be in [0, 1]");
    w.alpha[i] = alpha[i];
  }
  w.ee_position = r.Vec3("ee_position", w.ee_position);
  w.ee_orientation = r.Vec3("ee_orientation", w.ee_orientation);
  w.momentum = r.Vector("momentum", w.momentum, 6);
  w.base = r.Vector("base", w.base, 6);
  if ((w.ee_position.array() < 0).any() || (w.ee_orientation.array() < 0).any() || (w.momentum.array() < 0).any() ||
      (w.base.array() < 0).any())
    r.Fail("", "weights must be >= 0");
  w.leg_joint = r.Number("leg_joint", w.leg_joint, 0, 1e8);
  w.arm_joint = r.Number("arm_joint", w.arm_joint, 0, 1e8);
  w.lifted_leg_joint = r.Number("lifted_leg_joint", w.lifted_leg_joint, 0, 1e8);
  w.gait_force = r.Number("gait_force", w.gait_force, 0, 1e8);
  w.manipulation_force = r.Number("manipulation_force", w.manipulation_force, 0, 1e8);
  {
    const Eigen::VectorXd scale = r.Vector("manipulation_force_scale", Eigen::VectorXd(), -1);
    if ((scale.array() < 0).any() || (scale.array() > 1e6).any())
      r.Fail("manipulation_force_scale", "factors must be in [0, 1e6]");
    w.manipulation_force_scale.assign(scale.data(), scale.data() + scale.size());
  }
  w.leg_joint_velocity = r.Number("leg_joint_velocity", w.leg_joint_velocity, 0, 1e8);
  w.arm_joint_velocity = r.Number("arm_joint_velocity", w.arm_joint_velocity, 0, 1e8);
  w.arm_joint_acceleration = r.Number("arm_joint_acceleration", w.arm_joint_acceleration, 0, 1e8);
  w.slack = r.Number("slack", w.slack, 0, 1e12);
  w.slack_l1 = r.Number("slack_l1", w.slack_l1, 0, 1e12);
  w.penetration = r.Number("penetration", w.penetration, 0, 1e12);
  w.approach_speed = r.Number("approach_speed", w.approach_speed, 0, 1e12);
  w.approach_distance = r.Number("approach_distance", w.approach_distance, 1e-4, 10);
  w.slack_l1_smoothing = r.Number("slack_l1_smoothing", w.slack_l1_smoothing, 1e-9, 10);
  w.terminal_scale = r.Number("terminal_scale", w.terminal_scale, 0, 1e6);
  r.Finish();
}

/// Applies "a.b.c=value" to the YAML tree; every path segment must exist (list entries by index or `id`).
void ApplyOverride(YAML::Node root, const std::string& assignment, const std::string& file) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ScenarioError("--set '" + assignment + "': expected key=value (e.g. objects.door.stiffness=5)");
  const std::string key = assignment.substr(0, eq), value = assignment.substr(eq + 1);
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string part; std::getline(ss, part, '.');) parts.push_back(part);
  YAML::Node node = root;
  std::string walked;
  for (size_t i = 0; i < parts.size(); ++i) {
    const std::string& part = parts[i];
    const bool last = i + 1 == parts.size();
    YAML::Node next;
    if (node.IsSequence()) {
      bool found = false;
      for (size_t e = 0; e < node.size(); ++e) {
        if (std::to_string(e) == part || (node[e].IsMap() && node[e]["id"] && node[e]["id"].as<std::string>() == part)) {
          next = node[e];
          found = true;
          break;
        }
      }
      if (!found) throw ScenarioError("--set " + key + ": " + file + " has no entry '" + part + "' in " + walked);
    } else if (node.IsMap()) {
      // Keys the file does not write (optional sections included) may still be set: the parser's unknown-key
      // check afterwards rejects every name it does not know, with the full key path.
      if (!node[part] && !last) node[part] = YAML::Node(YAML::NodeType::Map);
      next = node[part];
    } else {
      throw ScenarioError("--set " + key + ": '" + walked + "' is a value, not a map or list");
    }
    walked += (walked.empty() ? "" : ".") + part;
    if (last) {
      YAML::Node parsed;
      try {
        parsed = YAML::Load(value);
      } catch (const YAML::Exception& e) {
        throw ScenarioError("--set " + key + ": cannot parse value '" + value + "'");
      }
      if (node.IsSequence()) {
        for (size_t e = 0; e < node.size(); ++e)
          if (std::to_string(e) == part) node[e] = parsed;
      } else {
        node[part] = parsed;
      }
      return;
    }
    node.reset(next);
  }
}

std::string ResolvePath(const std::string& path) {
  if (path.empty() || fs::path(path).is_absolute()) return path;
  const fs::path in_config = fs::path(ConfigRoot()).parent_path() / path;
  if (fs::exists(in_config)) return in_config.string();
  const fs::path in_root = fs::path(ConfigRoot()) / path;
  if (fs::exists(in_root)) return in_root.string();
  return path;
}

}  // namespace

std::string ConfigRoot() {
  if (const char* env = std::getenv("ALMA_CONFIG_DIR")) return env;
  return (fs::path(alma::paths::DataDir()) / "config").string();  // source tree or installed share/alma
}

std::vector<std::string> BuiltinScenarios() {
  std::vector<std::string> names;
  const fs::path dir = fs::path(ConfigRoot()) / "scenarios";
  if (!fs::is_directory(dir)) return names;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().extension() == ".yaml") names.push_back(entry.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string ScenarioFile(const std::string& name_or_file) {
  if (fs::exists(name_or_file) && fs::is_regular_file(name_or_file)) return name_or_file;
  const fs::path builtin = fs::path(ConfigRoot()) / "scenarios" / (name_or_file + ".yaml");
  if (!fs::exists(builtin)) {
    std::string known;
    for (const auto& n : BuiltinScenarios()) known += (known.empty() ? "" : ", ") + n;
    throw ScenarioError("scenario '" + name_or_file + "': no such file and no built-in scenario of that name (built-ins: " + known + ")");
  }
  return builtin.string();
}

namespace {

/// Deep merge: maps merge key by key, anything else (scalars, lists) replaces.
void MergeInto(YAML::Node base, const YAML::Node& over) {
  for (auto it = over.begin(); it != over.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    if (base[key] && base[key].IsMap() && it->second.IsMap()) MergeInto(base[key], it->second);
    else base[key] = YAML::Clone(it->second);
  }
}

YAML::Node LoadScenarioYaml(const std::string& file, int depth) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(file + ": invalid YAML: " + e.what());
  }
  if (!root.IsMap()) throw ScenarioError(file + ": expected a map of scenario keys");
  const YAML::Node extends = root["extends"], set = root["set"];
  if (!extends) {
    if (set) throw ScenarioError(file + ": key 'set': only with 'extends' (overrides of the scenario it extends)");
    return root;
  }
  // `extends: <scenario>`: that scenario's keys, this file's keys merged over them, then this file's `set`.
  if (!extends.IsScalar()) throw ScenarioError(file + ": key 'extends': expected a scenario name or file");
  if (depth >= 4) throw ScenarioError(file + ": key 'extends': more than 4 levels (a cycle?)");
  std::string parent_name = extends.as<std::string>();
  const fs::path sibling = fs::path(file).parent_path() / parent_name;
  const std::string parent = fs::exists(sibling) && fs::is_regular_file(sibling) ? sibling.string() : ScenarioFile(parent_name);
  YAML::Node merged;
  try {
    merged = LoadScenarioYaml(parent, depth + 1);
  } catch (const ScenarioError& e) {
    throw ScenarioError(file + ": key 'extends': " + e.what());
  }
  YAML::Node own = YAML::Clone(root);
  own.remove("extends");
  own.remove("set");
  MergeInto(merged, own);
  if (set) {
    if (!set.IsSequence()) throw ScenarioError(file + ": key 'set': expected a list of key=value overrides");
    for (size_t i = 0; i < set.size(); ++i) {
      if (!set[i].IsScalar()) throw ScenarioError(file + ": key 'set[" + std::to_string(i) + "]': expected key=value");
      ApplyOverride(merged, set[i].as<std::string>(), file);
    }
  }
  if (!own["name"]) merged["name"] = fs::path(file).stem().string();
  return merged;
}

}  // namespace

Scenario LoadScenario(const std::string& name_or_file, const std::vector<std::string>& overrides) {
  const std::string file = ScenarioFile(name_or_file);
  YAML::Node root = LoadScenarioYaml(file, 0);
  for (const auto& o : overrides) ApplyOverride(root, o, file);

  Scenario s;
  s.file = file;
  MapReader top(root, "", file);
  s.name = top.String("name", fs::path(file).stem().string());
  s.description = top.String("description", "");
  PlannerConfig& p = s.planner;

  MapReader robot = top.Child("robot");
  p.urdf_path = ResolvePath(robot.String("urdf", "config/robot/alma_c.urdf"));
  if (!fs::exists(p.urdf_path)) robot.Fail("urdf", "file '" + p.urdf_path + "' does not exist");
  p.base_position = robot.Vec3("base_position", p.base_position);
  p.base_euler_zyx = robot.Vec3("base_euler_zyx", p.base_euler_zyx);
  if (std::abs(p.base_euler_zyx[1]) > 1.2 || std::abs(p.base_euler_zyx[2]) > 1.2)
    robot.Fail("base_euler_zyx", "pitch and roll must be within +-1.2 rad");
  p.nominal_joints = robot.Vector("joints", Eigen::VectorXd(), -1);
  p.base_target_position = robot.Vec3("base_target_position", p.base_position);
  p.base_target_euler_zyx = robot.Vec3("base_target_euler_zyx", p.base_euler_zyx);
  p.base_target_speed = robot.Number("base_target_speed", 0.0, 0.0, 3.0);
  robot.Finish();

  YAML::Node objects = top.Raw("objects");
  if (objects) {
    if (!objects.IsSequence()) top.Fail("objects", "expected a list of objects");
    std::set<std::string> ids;
    for (size_t i = 0; i < objects.size(); ++i) {
      ObjectConfig o = ReadObject(MapReader(objects[i], "objects[" + std::to_string(i) + "]", file));
      if (!ids.insert(o.id).second) top.Fail("objects[" + std::to_string(i) + "].id", "duplicate object id '" + o.id + "'");
      p.objects.push_back(std::move(o));
    }
  }

  MapReader planner = top.Child("planner");
  p.horizon = planner.Number("horizon", p.horizon, 0.05, 10);
  p.dt = planner.Number("dt", p.dt, 1e-3, 0.2);
  if (p.Nodes() < 2) planner.Fail("dt", "the horizon must hold at least 2 nodes");
  if (const YAML::Node g = planner.Raw("gait"); g && g.IsMap()) {
    // Custom mode schedule (2.9): gait: {phases: [{stance: [LF, RF, LH, RH], duration: s}, ...], swing_height: m}
    MapReader gait = planner.Child("gait");
    const YAML::Node phases = gait.Raw("phases");
    if (!phases || !phases.IsSequence() || phases.size() == 0)
      gait.Fail("phases", "expected a non-empty list of {stance: [LF, RF, LH, RH], duration: s}");
    for (size_t i = 0; i < phases.size(); ++i) {
      MapReader phase(phases[i], gait.Path("phases[" + std::to_string(i) + "]"), file);
      const Eigen::VectorXd stance = phase.Vector("stance", Eigen::VectorXd(), kNumFeet, true);
      GaitPhase gp;
      for (int f = 0; f < kNumFeet; ++f) {
        if (stance[f] != 0.0 && stance[f] != 1.0) phase.Fail("stance", "expected 0 (swing) or 1 (stance) per foot");
        gp.stance[f] = stance[f] == 1.0;
      }
      gp.duration = phase.Number("duration", 0.0, 1e-3, 100, true);
      phase.Finish();
      p.gait_phases.push_back(gp);
    }
    p.gait = "custom";
    p.gait_swing_height = gait.Number("swing_height", p.gait_swing_height, 0, 0.5);
    gait.Finish();
  } else {
    p.gait = planner.String("gait", p.gait);
    try {
      Gait::FromName(p.gait);
    } catch (const std::invalid_argument& e) {
      planner.Fail("gait", e.what());
    }
  }
  p.gait_lead_in = planner.Number("gait_lead_in", p.gait_lead_in, 0, 100);
  if (planner.Raw("gait_switch")) {  // gait_switch: {time: s, to: <named gait>}
    MapReader sw = planner.Child("gait_switch");
    p.gait_switch_time = sw.Number("time", 0, 0, 1e4, true);
    p.gait_switch_to = sw.String("to", "", true);
    try {
      Gait::FromName(p.gait_switch_to);
    } catch (const std::invalid_argument& e) {
      sw.Fail("to", e.what());
    }
    sw.Finish();
  }
  p.paw_height = planner.Number("paw_height", p.paw_height, 0, 0.5);
  p.manipulation_frames = planner.Strings("contacts", p.manipulation_frames);
  {
    const Eigen::VectorXd radii = planner.Vector("contact_radii", Eigen::VectorXd(), -1);
    if (radii.size() != 0 && radii.size() != static_cast<int>(p.manipulation_frames.size()))
      planner.Fail("contact_radii", "expected one radius per entry of planner.contacts (" +
                                        std::to_string(p.manipulation_frames.size()) + ")");
    if ((radii.array() < 0).any() || (radii.array() > 0.5).any()) planner.Fail("contact_radii", "radii must be in [0, 0.5] m");
    p.manipulation_radii.assign(radii.data(), radii.data() + radii.size());
  }
  p.end_effector_frame = planner.String("end_effector", p.end_effector_frame);
  const std::string model = planner.String("contact_model", "complementarity");
  if (model == "complementarity") p.contact_model = ContactModel::kComplementarity;
  else if (model == "multi_phase") p.contact_model = ContactModel::kMultiPhase;
  else planner.Fail("contact_model", "expected complementarity or multi_phase, got '" + model + "'");
  p.multi_phase_switch_time = planner.Number("switch_time", p.multi_phase_switch_time, 0, 100);
  p.ee_target_position = planner.Vec3("ee_target_position", p.ee_target_position);
  p.ee_target_euler_zyx = planner.Vec3("ee_target_euler_zyx", p.ee_target_euler_zyx);
  ReadWeights(planner.Child("weights"), p.weights);
  if (!p.weights.manipulation_force_scale.empty() &&
      p.weights.manipulation_force_scale.size() != p.manipulation_frames.size())
    planner.Fail("weights.manipulation_force_scale", "expected one factor per entry of planner.contacts (" +
                                                        std::to_string(p.manipulation_frames.size()) + ")");
  {
    MapReader c = planner.Child("constraints");
    auto& cs = p.constraints;
    cs.friction_coefficient = c.Number("friction_coefficient", cs.friction_coefficient, 0.05, 2);
    cs.friction_epsilon = c.Number("friction_epsilon", cs.friction_epsilon, 1e-3, 100);
    cs.arm_velocity_limits = c.Bool("arm_velocity_limits", cs.arm_velocity_limits);
    cs.joint_position_limits = c.Bool("joint_position_limits", cs.joint_position_limits);
    cs.door_frame = c.Bool("door_frame", cs.door_frame);
    cs.arm_torque_limits = c.Bool("arm_torque_limits", cs.arm_torque_limits);
    cs.complementarity_bound = c.Number("complementarity_bound", cs.complementarity_bound, 0, 100);
    cs.open_contact_gap = c.Number("open_contact_gap", cs.open_contact_gap, 0, 10);
    cs.arm_torque_scale = c.Number("arm_torque_scale", cs.arm_torque_scale, 0.01, 10);
    cs.joint_limit_margin = c.Number("joint_limit_margin", cs.joint_limit_margin, 0, 0.5);
    cs.bound_barrier_mu = c.Number("bound_barrier_mu", cs.bound_barrier_mu, 1e-8, 10);
    cs.bound_barrier_delta = c.Number("bound_barrier_delta", cs.bound_barrier_delta, 1e-8, 1);
    c.Finish();
  }
  RunSettings& run = s.run;
  run.mpc_rate = planner.Number("mpc_rate", run.mpc_rate, 1, 1000);
  run.iterations_per_update = planner.Integer("iterations_per_update", run.iterations_per_update, 1, 100);
  run.initial_iterations = planner.Integer("initial_iterations", run.initial_iterations, 1, 1000);
  run.restart_after_failed_line_searches =
      planner.Integer("restart_after_failed_line_searches", run.restart_after_failed_line_searches, 0, 1000);
  run.restart_iterations = planner.Integer("restart_iterations", run.restart_iterations, 1, 1000);
  run.threads = planner.Integer("threads", run.threads, 1, 16);
  planner.Finish();

  MapReader runr = top.Child("run");
  run.duration = runr.Number("duration", run.duration, 0.01, 600);
  run.plant_step = runr.Number("plant_step", run.plant_step, 1e-4, 0.01);
  run.feedback = runr.Bool("feedback", run.feedback);
  runr.Finish({"sim"});  // `run.sim` holds full-stack settings read by `alma scenario run`
  if (root["run"] && root["run"]["sim"]) s.run.sim_yaml = YAML::Dump(root["run"]["sim"]);

  YAML::Node criteria = top.Raw("criteria");
  if (criteria) {
    if (!criteria.IsSequence()) top.Fail("criteria", "expected a list");
    for (size_t i = 0; i < criteria.size(); ++i) {
      MapReader c(criteria[i], "criteria[" + std::to_string(i) + "]", file);
      Criterion cr;
      cr.metric = c.String("metric", "", true);
      cr.name = c.String("name", cr.metric);
      cr.object = c.String("object", "");
      cr.contact = c.String("contact", "");
      cr.threshold = c.Number("threshold", 0, -kInf, kInf, true);
      cr.at_least = c.Bool("at_least", false);
      const Eigen::VectorXd window = c.Vector("window", Eigen::Vector2d(0, kInf), 2);
      if (!(window[0] >= 0 && window[1] > window[0])) c.Fail("window", "expected [from, to] with 0 <= from < to (s)");
      cr.window_start = window[0];
      cr.window_end = window[1];
      if (!cr.object.empty() &&
          std::none_of(p.objects.begin(), p.objects.end(), [&](const ObjectConfig& o) { return o.id == cr.object; }))
        c.Fail("object", "no object with id '" + cr.object + "'");
      c.Finish();
      s.criteria.push_back(cr);
    }
  }
  top.Finish();
  return s;
}

}  // namespace alma::planner
