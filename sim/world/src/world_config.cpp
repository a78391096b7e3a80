// World YAML -> WorldConfig, validated: every error names the file, the key path and what was expected.
#include "alma/paths/data_dir.hpp"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "alma/sim/world.hpp"

namespace alma::sim {
namespace {

namespace fs = std::filesystem;

// A map node with the set of keys it allows; unknown keys are errors.
class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string path, const std::string& source, std::set<std::string> allowed)
      : node_(node), path_(std::move(path)), source_(source) {
    if (!node_.IsMap()) Fail(path_, "a mapping");
    for (const auto& kv : node_) {
      const std::string key = kv.first.as<std::string>();
      if (!allowed.count(key)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        throw std::runtime_error(source_ + ": unknown key '" + Join(key) + "' (allowed here: " + list + ")");
      }
    }
  }
  bool Has(const std::string& key) const { return static_cast<bool>(node_[key]); }
  YAML::Node Node(const std::string& key) const { return node_[key]; }
  std::string Join(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  double Number(const std::string& key, double def, double lo = -1e300, double hi = 1e300,
                const char* what = nullptr) const {
    if (!Has(key)) return def;
    double v = 0.0;
    try {
      v = node_[key].as<double>();
    } catch (const YAML::Exception&) {
      Fail(Join(key), "a number");
    }
    if (!(v >= lo && v <= hi)) {
      std::ostringstream s;
      s << (what ? what : "a number in range") << " [" << lo << ", " << hi << "], got " << v;
      Fail(Join(key), s.str());
    }
    return v;
  }
  double Positive(const std::string& key, double def) const {
    const double v = Number(key, def);
    if (!(v > 0.0)) Fail(Join(key), "a positive number, got " + std::to_string(v));
    return v;
  }
  double NonNegative(const std::string& key, double def) const {
    const double v = Number(key, def);
    if (!(v >= 0.0)) Fail(Join(key), "a number >= 0, got " + std::to_string(v));
    return v;
  }
  bool Bool(const std::string& key, bool def) const {
    if (!Has(key)) return def;
    try {
      return node_[key].as<bool>();
    } catch (const YAML::Exception&) {
      Fail(Join(key), "true or false");
    }
    return def;
  }
  std::string String(const std::string& key, const std::string& def, bool required = false) const {
    if (!Has(key)) {
      if (required) Fail(Join(key), "a string (required key missing)");
      return def;
    }
    if (!node_[key].IsScalar()) Fail(Join(key), "a string");
    return node_[key].as<std::string>();
  }
  Eigen::Vector3d Vec3(const std::string& key, const Eigen::Vector3d& def) const {
    if (!Has(key)) return def;
    const YAML::Node n = node_[key];
    if (!n.IsSequence() || n.size() != 3) Fail(Join(key), "a list of 3 numbers");
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) {
      try {
        v[i] = n[i].as<double>();
      } catch (const YAML::Exception&) {
        Fail(Join(key), "a list of 3 numbers");
      }
    }
    return v;
  }
  [[noreturn]] void Fail(const std::string& key, const std::string& expected) const {
    throw std::runtime_error(source_ + ": key '" + key + "': expected " + expected);
  }

 private:
  YAML::Node node_;
  std::string path_;
  const std::string& source_;
};

Eigen::Isometry3d Pose(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = xyz;
  return T;
}

NoiseSpec Noise(const MapReader& parent, const std::string& key, const std::string& source) {
  NoiseSpec n;
  if (!parent.Has(key)) return n;
  MapReader r(parent.Node(key), parent.Join(key), source, {"stddev", "bias"});
  n.stddev = r.NonNegative("stddev", 0.0);
  n.bias = r.Number("bias", 0.0);
  return n;
}

}  // namespace

WorldConfig ParseWorldConfig(const std::string& yaml, const std::string& source, const std::string& base_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(source + ": not valid YAML: " + e.what());
  }
  WorldConfig c;
  c.source = source;
  MapReader top(root, "", source, {"world", "ground", "robot", "objects", "sensors"});
  if (top.Has("world")) {
    MapReader w(top.Node("world"), "world", source, {"dt", "gravity", "seed", "solver_iterations"});
    c.dt = w.Number("dt", 0.001, 1e-5, 0.01, "a step in seconds within");
    c.gravity = w.Number("gravity", -9.81, -100.0, 100.0);
    c.seed = static_cast<std::uint64_t>(w.Number("seed", 1.0, 0.0, 1.8e19));
    c.solver_iterations = static_cast<int>(w.Number("solver_iterations", 10, 1, 1000));
  }
  if (top.Has("ground")) {
    MapReader g(top.Node("ground"), "ground", source, {"enabled", "friction", "restitution"});
    c.ground = g.Bool("enabled", true);
    c.ground_friction = g.NonNegative("friction", 0.8);
    c.ground_restitution = g.Number("restitution", 0.0, 0.0, 1.0);
  }
  if (!top.Has("robot")) top.Fail("robot", "a mapping with at least 'urdf' (required key missing)");
  {
    MapReader r(top.Node("robot"), "robot", source,
                {"urdf", "floating_base", "base_position", "base_rpy", "initial_joints", "joint_order", "collisions",
                 "friction", "friction_anchors", "joint_damping_scale", "joint_friction_scale", "joint_limits", "place_on_ground"});
    const std::string urdf = r.String("urdf", "", true);
    fs::path p(urdf);
    if (p.is_relative()) {
      const fs::path rel = fs::path(base_dir) / p;
      if (fs::exists(rel)) p = rel;
    }
    if (!fs::exists(p)) {
      throw std::runtime_error(source + ": key 'robot.urdf': URDF file '" + urdf + "' not found (looked in '" +
                               base_dir + "' and the current directory)");
    }
    c.urdf = p.string();
    c.floating_base = r.Bool("floating_base", true);
    c.base_pose = Pose(r.Vec3("base_position", Eigen::Vector3d::Zero()), r.Vec3("base_rpy", Eigen::Vector3d::Zero()));
    if (r.Has("initial_joints")) {
      const YAML::Node j = r.Node("initial_joints");
      if (!j.IsMap()) r.Fail("robot.initial_joints", "a mapping joint name -> position");
      for (const auto& kv : j) {
        const std::string name = kv.first.as<std::string>();
        double v = 0.0;
        try {
          v = kv.second.as<double>();
        } catch (const YAML::Exception&) {
          r.Fail("robot.initial_joints." + name, "a number");
        }
        c.initial_joints.push_back({name, v});
      }
    }
    if (r.Has("joint_order")) {
      try {
        c.joint_order = r.Node("joint_order").as<std::vector<std::string>>();
      } catch (const YAML::Exception&) {
        r.Fail("robot.joint_order", "a list of joint names");
      }
    }
    c.robot_collisions = r.Bool("collisions", true);
    c.robot_friction = r.NonNegative("friction", 1.0);
    c.friction_anchors = r.Bool("friction_anchors", true);
    c.joint_damping_scale = r.NonNegative("joint_damping_scale", 1.0);
    c.joint_friction_scale = r.NonNegative("joint_friction_scale", 1.0);
    c.joint_limits = r.Bool("joint_limits", true);
    c.place_on_ground = r.Bool("place_on_ground", false);
  }
  if (top.Has("objects")) {
    const YAML::Node objs = top.Node("objects");
    if (!objs.IsSequence()) top.Fail("objects", "a list of objects");
    std::set<std::string> names;
    for (size_t i = 0; i < objs.size(); ++i) {
      const std::string path = "objects[" + std::to_string(i) + "]";
      if (!objs[i].IsMap() || !objs[i]["kind"]) top.Fail(path + ".kind", "door, ball or box (required key missing)");
      const std::string kind = objs[i]["kind"].as<std::string>();
      std::string name;
      if (kind == "door") {
        MapReader d(objs[i], path, source,
                    {"kind", "name", "position", "yaw", "width", "height", "thickness", "mass", "stiffness", "damping",
                     "coulomb", "rest_angle", "initial_angle", "range", "friction"});
        DoorSpec s;
        s.name = name = d.String("name", "door" + std::to_string(c.doors.size()));
        s.hinge_pose = Pose(d.Vec3("position", Eigen::Vector3d::Zero()), Eigen::Vector3d(0, 0, d.Number("yaw", 0.0)));
        s.width = d.Positive("width", s.width);
        s.height = d.Positive("height", s.height);
        s.thickness = d.Positive("thickness", s.thickness);
        s.mass = d.Positive("mass", s.mass);
        s.stiffness = d.NonNegative("stiffness", 0.0);
        s.damping = d.NonNegative("damping", 0.0);
        s.coulomb = d.NonNegative("coulomb", 0.0);
        s.rest_angle = d.Number("rest_angle", 0.0);
        s.initial_angle = d.Number("initial_angle", s.rest_angle);
        s.friction = d.NonNegative("friction", s.friction);
        if (d.Has("range")) {
          const YAML::Node rg = d.Node("range");
          if (!rg.IsSequence() || rg.size() != 2) d.Fail(path + ".range", "[lower, upper] in rad");
          s.lower = rg[0].as<double>();
          s.upper = rg[1].as<double>();
          if (!(s.lower < s.upper)) d.Fail(path + ".range", "lower < upper");
        }
        if (s.initial_angle < s.lower || s.initial_angle > s.upper) {
          d.Fail(path + ".initial_angle", "an angle inside range");
        }
        c.doors.push_back(s);
      } else if (kind == "ball") {
        MapReader b(objs[i], path, source,
                    {"kind", "name", "radius", "mass", "restitution", "friction", "position", "velocity", "attached_to"});
        BallSpec s;
        s.name = name = b.String("name", "ball" + std::to_string(c.balls.size()));
        s.radius = b.Positive("radius", s.radius);
        s.mass = b.Positive("mass", s.mass);
        s.restitution = b.Number("restitution", s.restitution, 0.0, 1.0);
        s.friction = b.NonNegative("friction", s.friction);
        s.position = b.Vec3("position", s.position);
        s.velocity = b.Vec3("velocity", s.velocity);
        s.attached_to = b.String("attached_to", "");
        s.key = path;
        if (!s.attached_to.empty() && objs[i]["position"])
          b.Fail(path + ".position", "no position for a ball with attached_to (it starts at the frame '" + s.attached_to + "')");
        if (!s.attached_to.empty() && objs[i]["velocity"])
          b.Fail(path + ".velocity", "no velocity for a ball with attached_to (it moves with the frame '" + s.attached_to + "')");
        c.balls.push_back(s);
      } else if (kind == "box") {
        MapReader b(objs[i], path, source,
                    {"kind", "name", "size", "mass", "friction", "restitution", "position", "rpy"});
        BoxSpec s;
        s.name = name = b.String("name", "box" + std::to_string(c.boxes.size()));
        s.size = b.Vec3("size", s.size);
        if (!(s.size.minCoeff() > 0.0)) b.Fail(path + ".size", "three positive lengths");
        s.mass = b.Positive("mass", s.mass);
        s.friction = b.NonNegative("friction", s.friction);
        s.restitution = b.Number("restitution", 0.0, 0.0, 1.0);
        s.pose = Pose(b.Vec3("position", Eigen::Vector3d::Zero()), b.Vec3("rpy", Eigen::Vector3d::Zero()));
        c.boxes.push_back(s);
      } else {
        throw std::runtime_error(source + ": key '" + path + ".kind': unknown object kind '" + kind +
                                 "' (expected door, ball or box)");
      }
      if (!names.insert(name).second) top.Fail(path + ".name", "a unique object name ('" + name + "' repeats)");
    }
  }
  if (top.Has("sensors")) {
    MapReader s(top.Node("sensors"), "sensors", source, {"imu", "encoders"});
    if (s.Has("imu")) {
      MapReader m(s.Node("imu"), "sensors.imu", source, {"link", "orientation", "angular_velocity", "linear_acceleration"});
      c.imu.link = m.String("link", "");
      c.imu.orientation = Noise(m, "orientation", source);
      c.imu.angular_velocity = Noise(m, "angular_velocity", source);
      c.imu.linear_acceleration = Noise(m, "linear_acceleration", source);
    }
    if (s.Has("encoders")) {
      MapReader e(s.Node("encoders"), "sensors.encoders", source, {"q", "qd", "tau"});
      c.encoders.q = Noise(e, "q", source);
      c.encoders.qd = Noise(e, "qd", source);
      c.encoders.tau = Noise(e, "tau", source);
    }
  }
  return c;
}

std::string SourceDir() { return alma::paths::DataDir(); }

WorldConfig LoadWorldConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("world file '" + path + "' cannot be opened");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseWorldConfig(ss.str(), path, fs::path(path).parent_path().string());
}

}  // namespace alma::sim
