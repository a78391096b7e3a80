// World and launch files of the full stack, generated from a scenario (docs/scenarios.md).
#include "alma/scenario/stack.hpp"

#include "alma/planner/contact_implicit_problem.hpp"
#include "alma/planner/plan_runner.hpp"

#include <algorithm>
#include <cmath>
#include <set>

namespace alma::scenario {

namespace {

using planner::ScenarioError;

[[noreturn]] void Fail(const planner::Scenario& s, const std::string& key, const std::string& what) {
  throw ScenarioError(s.file + ": key 'run.sim." + key + "': " + what);
}

void CheckKeys(const planner::Scenario& s, const YAML::Node& node, const std::string& prefix,
               const std::set<std::string>& allowed) {
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      Fail(s, prefix + key, "unknown key (expected one of: " + list + ")");
    }
  }
}

double Number(const planner::Scenario& s, const YAML::Node& n, const std::string& key, double lo, double hi) {
  double v = 0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    Fail(s, key, "expected a number, got '" + (n.IsScalar() ? n.Scalar() : std::string("a map or list")) + "'");
  }
  if (!(v >= lo && v <= hi)) Fail(s, key, "expected a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

std::string OneOf(const planner::Scenario& s, const YAML::Node& n, const std::string& key,
                  const std::set<std::string>& values) {
  const std::string v = n.IsScalar() ? n.Scalar() : "";
  if (!values.count(v)) {
    std::string list;
    for (const auto& a : values) list += (list.empty() ? "" : ", ") + a;
    Fail(s, key, "expected one of " + list + ", got '" + v + "'");
  }
  return v;
}

bool Bool(const planner::Scenario& s, const YAML::Node& n, const std::string& key) {
  return OneOf(s, n, key, {"true", "false"}) == "true";
}

YAML::Node Vec(const Eigen::Vector3d& v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (int i = 0; i < 3; ++i) n.push_back(v[i]);
  n.SetStyle(YAML::EmitterStyle::Flow);
  return n;
}

}  // namespace

const std::vector<std::string>& FullStackMetrics() {
  static const std::vector<std::string> names = {
      "object_final_error", "estimate_error_max_rel", "peak_normal_force", "base_height_min",
      "base_position_error_max", "goal_distance", "foot_slip_max", "contact_impulse_share", "contact_impulse",
      "first_contact_time", "first_contact_edge_distance", "initial_edge_distance", "landing_error", "release_time"};
  return names;
}

const std::vector<std::string>& ContactSlots() {
  static const std::vector<std::string> slots = {"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT", "ARM_EE", "ARM_ELBOW"};
  return slots;
}

double PlannerCoordinate(planner::ObjectKind kind, int dof, double sim_value) {
  return kind == planner::ObjectKind::kDoor && dof == 0 ? -sim_value : sim_value;
}

StackSettings ReadStackSettings(const planner::Scenario& s) {
  StackSettings out;
  YAML::Node sim;
  if (!s.run.sim_yaml.empty()) {
    try {
      sim = YAML::Load(s.run.sim_yaml);
    } catch (const YAML::Exception& e) {
      throw ScenarioError(s.file + ": key 'run.sim': invalid YAML: " + e.what());
    }
  }
  if (sim && !sim.IsNull() && !sim.IsMap()) throw ScenarioError(s.file + ": key 'run.sim': expected a map");
  bool have_criteria = false;
  if (sim && sim.IsMap()) {
    CheckKeys(s, sim, "",
              {"mode", "backend", "estimator", "wbc", "door_coulomb", "door_friction", "solver_iterations", "criteria",
               "params", "set"});
    if (const YAML::Node set = sim["set"]) {
      if (!set.IsSequence()) Fail(s, "set", "expected a list of key=value overrides");
      for (size_t i = 0; i < set.size(); ++i) {
        const std::string key = "set[" + std::to_string(i) + "]";
        if (!set[i].IsScalar() || set[i].as<std::string>().find('=') == std::string::npos)
          Fail(s, key, "expected key=value (as alma scenario run --set)");
        out.set.push_back(set[i].as<std::string>());
      }
    }
    if (const YAML::Node extra = sim["params"]) {
      if (!extra.IsMap()) Fail(s, "params", "expected a map {component: {parameter: value}}");
      CheckKeys(s, extra, "params.", {"sim", "joint_driver", "can_emulator", "estimator", "planner", "wbc"});
      for (auto it = extra.begin(); it != extra.end(); ++it)
        if (!it->second.IsMap()) Fail(s, "params." + it->first.as<std::string>(), "expected a map of parameters");
      out.params = YAML::Clone(extra);
    }
    if (sim["mode"]) out.lockstep = OneOf(s, sim["mode"], "mode", {"lockstep", "realtime"}) == "lockstep";
    if (sim["backend"]) out.can_backend = OneOf(s, sim["backend"], "backend", {"sim", "can"}) == "can";
    if (sim["estimator"])
      out.ground_truth_estimator =
          OneOf(s, sim["estimator"], "estimator", {"open_loop", "ground_truth"}) == "ground_truth";
    if (sim["door_coulomb"]) out.door_coulomb = Number(s, sim["door_coulomb"], "door_coulomb", 0, 100);
    if (sim["door_friction"]) out.door_friction = Number(s, sim["door_friction"], "door_friction", 0, 2);
    if (sim["solver_iterations"])
      out.solver_iterations = static_cast<int>(Number(s, sim["solver_iterations"], "solver_iterations", 1, 1000));
    if (const YAML::Node w = sim["wbc"]) {
      if (!w.IsMap()) Fail(s, "wbc", "expected a map {rate_hz, mode, use_feedback}");
      CheckKeys(s, w, "wbc.", {"rate_hz", "mode", "use_feedback"});
      if (w["rate_hz"]) out.wbc_rate_hz = Number(s, w["rate_hz"], "wbc.rate_hz", 50, 1000);
      if (w["mode"]) out.wbc_mode = OneOf(s, w["mode"], "wbc.mode", {"hierarchical", "weighted"});
      if (w["use_feedback"]) out.wbc_feedback = Bool(s, w["use_feedback"], "wbc.use_feedback");
    }
    if (const YAML::Node c = sim["criteria"]) {
      if (!c.IsSequence()) Fail(s, "criteria", "expected a list of {name, metric, object, threshold, at_least}");
      have_criteria = true;
      for (size_t i = 0; i < c.size(); ++i) {
        const std::string key = "criteria[" + std::to_string(i) + "]";
        if (!c[i].IsMap()) Fail(s, key, "expected a map");
        CheckKeys(s, c[i], key + ".", {"name", "metric", "object", "contact", "threshold", "at_least", "window"});
        planner::Criterion cr;
        if (!c[i]["metric"]) Fail(s, key + ".metric", "missing (a metric name, docs/scenarios.md)");
        cr.metric = c[i]["metric"].as<std::string>();
        const auto& known = FullStackMetrics();
        if (std::find(known.begin(), known.end(), cr.metric) == known.end()) {
          std::string list;
          for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
          Fail(s, key + ".metric", "unknown full-stack metric '" + cr.metric + "' (one of: " + list + ")");
        }
        cr.name = c[i]["name"] ? c[i]["name"].as<std::string>() : cr.metric;
        cr.object = c[i]["object"] ? c[i]["object"].as<std::string>() : "";
        cr.contact = c[i]["contact"] ? c[i]["contact"].as<std::string>() : "";
        const auto& slots = ContactSlots();
        if (!cr.contact.empty() && std::find(slots.begin(), slots.end(), cr.contact) == slots.end())
          Fail(s, key + ".contact", "unknown contact frame '" + cr.contact +
                                        "' (LF_FOOT, RF_FOOT, LH_FOOT, RH_FOOT, ARM_EE or ARM_ELBOW)");
        if (const YAML::Node w = c[i]["window"]) {
          if (!w.IsSequence() || w.size() != 2) Fail(s, key + ".window", "expected [from, to] in seconds");
          cr.window_start = Number(s, w[0], key + ".window[0]", 0, 1e6);
          cr.window_end = Number(s, w[1], key + ".window[1]", 0, 1e6);
          if (!(cr.window_end > cr.window_start)) Fail(s, key + ".window", "expected from < to");
        }
        if (!c[i]["threshold"]) Fail(s, key + ".threshold", "missing (a number)");
        cr.threshold = Number(s, c[i]["threshold"], key + ".threshold", -1e12, 1e12);
        cr.at_least = c[i]["at_least"] ? Bool(s, c[i]["at_least"], key + ".at_least") : false;
        if (!cr.object.empty()) {
          bool found = false;
          for (const auto& o : s.planner.objects) found = found || o.id == cr.object;
          if (!found) Fail(s, key + ".object", "no object with id '" + cr.object + "'");
        }
        out.criteria.push_back(cr);
      }
    }
  }
  if (!have_criteria) {
    // Defaults from the planner criteria: the final object error at the full stack's tolerance (the thesis reports
    // 0.1 rad on the robot), the open-loop estimate within 15 % (fig. 3.13), and the robot upright. Penetration and
    // pulling are properties of the planner's model (Bullet contacts cannot pull or stay penetrated).
    for (const auto& c : s.criteria) {
      if (c.metric == "landing_error" || c.metric == "release_time") {  // ball throw (3.4.2), the simulator's truth
        planner::Criterion cr = c;
        if (c.metric == "landing_error") cr.threshold = std::max(c.threshold, 0.15);
        out.criteria.push_back(cr);
      }
      if (c.metric == "object_final_error") {
        planner::Criterion cr = c;
        cr.threshold = std::max(c.threshold, 0.1);
        out.criteria.push_back(cr);
        if (!out.ground_truth_estimator)
          out.criteria.push_back({c.object + "_estimate_error_rel", "estimate_error_max_rel", c.object, "", 0.15, false});
      }
    }
    out.criteria.push_back({"base_height_min_m", "base_height_min", "", "", 0.3, true});
  }
  // The estimator component estimates doors only (docs/estimator.md): a ball's state comes from the simulator.
  for (const auto& o : s.planner.objects)
    if (o.kind == planner::ObjectKind::kBall && !out.ground_truth_estimator)
      Fail(s, "estimator", "object '" + o.id + "' is a ball: the open-loop estimator does not estimate balls, set "
                           "run.sim.estimator: ground_truth (the simulator's ball state, docs/scenarios.md)");
  return out;
}

planner::Scenario LoadFullStackScenario(const std::string& name_or_file, const std::vector<std::string>& overrides,
                                        std::vector<std::string>* all_overrides) {
  const planner::Scenario file_only = planner::LoadScenario(name_or_file, overrides);
  std::vector<std::string> all = ReadStackSettings(file_only).set;
  if (all.empty()) {
    if (all_overrides) *all_overrides = overrides;
    return file_only;
  }
  all.insert(all.end(), overrides.begin(), overrides.end());
  planner::Scenario s;
  try {
    s = planner::LoadScenario(name_or_file, all);
  } catch (const planner::ScenarioError& e) {
    throw planner::ScenarioError(std::string(e.what()) + " (with the overrides of run.sim.set)");
  }
  if (all_overrides) *all_overrides = all;
  return s;
}

planner::PlannerConfig ResolvedConfig(const planner::Scenario& s, const model::Model& model) {
  return planner::ResolveRobotDefaults(model, s.planner);
}

namespace {
/// A door's shared description for the simulator's world file and the estimator's parameters: the hinge position
/// under `position_key`, the panel and its dynamics; angles with `angle_sign` (-1: the simulator's convention).
void AddDoorDescription(YAML::Node& n, const planner::ObjectConfig& o, const char* position_key, double angle_sign) {
  const auto& d = o.door;
  n[position_key] = Vec(d.hinge_position);
  n["yaw"] = d.yaw;
  n["width"] = d.width;
  n["height"] = d.height;
  n["thickness"] = d.thickness;
  n["mass"] = d.mass;
  n["stiffness"] = d.stiffness;
  n["damping"] = d.damping;
  n["rest_angle"] = angle_sign * d.rest_angle;
  n["initial_angle"] = o.initial_position.size() > 0 ? angle_sign * o.initial_position[0] : 0.0;
}
}  // namespace

YAML::Node MakeWorld(const planner::Scenario& s, const planner::PlannerConfig& c, const StackSettings& settings) {
  YAML::Node w;
  w["world"]["dt"] = 0.001;
  w["world"]["gravity"] = -9.81;
  w["world"]["seed"] = 1;
  w["world"]["solver_iterations"] = settings.solver_iterations;
  w["ground"]["friction"] = 0.8;
  w["ground"]["restitution"] = 0.0;
  YAML::Node robot;
  robot["urdf"] = c.urdf_path;
  robot["base_position"] = Vec(Eigen::Vector3d(c.base_position.x(), c.base_position.y(), c.base_position.z() + 0.05));
  // base_rpy = (roll, pitch, yaw) from the planner's ZYX angles (yaw, pitch, roll).
  robot["base_rpy"] = Vec(Eigen::Vector3d(c.base_euler_zyx[2], c.base_euler_zyx[1], c.base_euler_zyx[0]));
  robot["place_on_ground"] = true;
  const model::Model model = model::Model::FromUrdfFile(c.urdf_path, model::ModelOptions::AlmaC());
  YAML::Node joints;
  for (int i = 0; i < model.nj() && i < c.nominal_joints.size(); ++i) joints[model.joint_names()[i]] = c.nominal_joints[i];
  joints.SetStyle(YAML::EmitterStyle::Flow);
  robot["initial_joints"] = joints;
  w["robot"] = robot;
  YAML::Node objects(YAML::NodeType::Sequence);
  for (const auto& o : c.objects) {
    YAML::Node n;
    n["name"] = o.id;
    if (o.kind == planner::ObjectKind::kDoor) {
      n["kind"] = "door";
      AddDoorDescription(n, o, "position", -1.0);
      n["coulomb"] = settings.door_coulomb;
      n["friction"] = settings.door_friction;
      YAML::Node range(YAML::NodeType::Sequence);
      range.push_back(-2.5);  // planner angles up to 2.5 rad, and 0.1 rad towards the robot
      range.push_back(0.1);
      range.SetStyle(YAML::EmitterStyle::Flow);
      n["range"] = range;
    } else if (o.kind == planner::ObjectKind::kBall) {
      n["kind"] = "ball";
      n["radius"] = o.ball.radius;
      n["mass"] = o.ball.mass;
      if (!o.attached_to.empty()) {
        n["attached_to"] = o.attached_to;  // held at the frame until the planner releases it (docs/sim.md, "Grasp")
      } else {
        n["position"] = Vec(o.initial_position.head<3>());
        n["velocity"] = Vec(o.initial_velocity.size() >= 3 ? Eigen::Vector3d(o.initial_velocity.head<3>())
                                                            : Eigen::Vector3d::Zero());
      }
    } else {
      const auto& b = o.box;
      n["kind"] = "box";
      n["size"] = Vec(b.size);
      n["mass"] = b.mass;
      n["friction"] = b.friction;
      n["position"] = Vec(Eigen::Vector3d(o.initial_position[0], o.initial_position[1], 0.5 * b.size.z()));
    }
    objects.push_back(n);
  }
  w["objects"] = objects;
  w["sensors"]["imu"]["angular_velocity"]["stddev"] = 0.002;
  w["sensors"]["imu"]["linear_acceleration"]["stddev"] = 0.02;
  w["sensors"]["encoders"]["q"]["stddev"] = 1e-4;
  w["sensors"]["encoders"]["qd"]["stddev"] = 0.002;
  w["sensors"]["encoders"]["tau"]["stddev"] = 0.05;
  return w;
}

YAML::Node MakeLaunch(const planner::Scenario& s, const std::vector<std::string>& overrides,
                      const std::string& world_file, const StackSettings& settings) {
  auto component = [&settings](const std::string& name, const std::string& type, YAML::Node params, bool sim_clock) {
    if (settings.params && settings.params[name])  // run.sim.params.<name> over the generated parameters
      for (auto it = settings.params[name].begin(); it != settings.params[name].end(); ++it)
        params[it->first.as<std::string>()] = it->second;
    YAML::Node n;
    n["name"] = name;
    n["type"] = type;
    if (sim_clock) n["clock"] = "sim";
    n["params"] = params;
    return n;
  };
  YAML::Node launch;
  YAML::Node sim_process;
  sim_process["name"] = "sim";
  {
    YAML::Node p;
    p["world"] = world_file;
    p["mode"] = settings.lockstep ? "lockstep" : "realtime";
    YAML::Node participants(YAML::NodeType::Sequence);
    participants.push_back("control");
    p["lockstep_participants"] = participants;
    YAML::Node periods(YAML::NodeType::Sequence);
    periods.push_back(1);
    p["lockstep_periods"] = periods;
    p["lockstep_timeout_s"] = 10.0;
    p["duration_s"] = s.run.duration;
    sim_process["components"].push_back(component("sim", "sim", p, false));
    YAML::Node d;
    d["urdf"] = s.planner.urdf_path;
    if (settings.can_backend) {
      // joint driver -> user-space CAN buses -> emulated actuators -> Bullet (docs/can-protocol.md)
      const std::string can_config = planner::ConfigRoot() + "/hw/alma_c_can.yaml";
      YAML::Node emulator;
      emulator["config"] = can_config;
      emulator["mode"] = "hil";
      emulator["urdf"] = s.planner.urdf_path;  // the actuators' stable PD (joint inertias)
      sim_process["components"].push_back(component("can_emulator", "can_emulator", emulator, false));
      d["backend"] = "can";
      d["can"]["config"] = can_config;
      d["can"]["cycle"] = "status";
      d["can"]["imu_topic"] = "/alma/sim/imu";
      d["can"]["status_timeout_s"] = 0.5;
      d["can"]["connect_timeout_s"] = 20;
    } else {
      d["backend"] = "sim";
    }
    // Lockstep: JointCommand reliable and acknowledged before the control host answers its tick, so the driver
    // has the WBC's command of step k before the simulator takes step k + 1 (docs/runtime.md, "Simulation clock").
    if (settings.lockstep) d["command_qos"] = "lockstep_command";
    sim_process["components"].push_back(component("joint_driver", "joint_driver", d, false));
  }
  YAML::Node control;
  control["name"] = "control";
  {
    YAML::Node e;
    e["rate_hz"] = 1000;
    e["urdf"] = s.planner.urdf_path;
    e["use_ground_truth"] = settings.ground_truth_estimator;
    e["convergence_updates"] = 10;  // the robot starts at rest on flat ground: 10 ms are enough (start-up hold meanwhile)
    // Contact flags from the estimated foot forces: with a fixed all-stance schedule a swinging foot drags the base
    // height estimate by the swing height (8 cm when trotting), and the WBC then pushes the robot off the ground.
    e["contact_source"] = "force";
    // x/y are not observable: start the estimate where the world places the robot (the scenario's base position;
    // at 0 a robot placed 0.4 m back believed its arm was at the door and stopped short of it).
    e["initial_base_x"] = s.planner.base_position.x();
    e["initial_base_y"] = s.planner.base_position.y();
    // The arm's push from a momentum observer: the quasi-static J^T f = g - tau read the arm's accelerations as
    // forces (docs/estimator.md).
    e["manipulation_observer_gain"] = 50.0;
    e["manipulation_force_threshold"] = 2.0;  // the observer's error on a swinging arm stays below 2 N (its test)
    // Open-loop door estimates (thesis 3.5) driven by every manipulation contact point of the planner: the arm
    // frames' forces from the arm torques, a foot's from its leg torques (docs/estimator.md). A frame counts as a
    // contact while it is within its radius (planner.contact_radii; defaults: the 2.5 cm ARM_EE sphere, the 3 cm
    // feet, the 4.5 cm upper arm at ARM_ELBOW) + 2 cm of a panel, the elbow + 5 mm: its push is seen by the two
    // shoulder joints only and reads high in a hold, and an estimate driven by it runs ahead of the panel up to the
    // gate (a spring door held by the elbow: 22 % with 2 cm, docs/scenarios.md).
    YAML::Node contact_frames(YAML::NodeType::Sequence), gaps(YAML::NodeType::Sequence), radii(YAML::NodeType::Sequence),
        door_ids(YAML::NodeType::Sequence);
    for (size_t i = 0; i < s.planner.manipulation_frames.size(); ++i) {
      const std::string& f = s.planner.manipulation_frames[i];
      const double fallback = f == "ARM_ELBOW" ? 0.045 : f.size() > 5 && f.compare(f.size() - 5, 5, "_FOOT") == 0 ? 0.03 : 0.025;
      const double radius = i < s.planner.manipulation_radii.size() ? s.planner.manipulation_radii[i] : fallback;
      contact_frames.push_back(f);
      gaps.push_back(radius + (f == "ARM_ELBOW" ? 0.005 : 0.02));
      radii.push_back(radius);
    }
    e["manipulation_frames"] = contact_frames;
    e["contact_gaps"] = gaps;
    // The same spheres bound the door estimate: no frame is inside a panel (non-penetration (2.13), the force
    // estimate lags a kick and cannot tell a stance foot's ground friction from a push; docs/estimator.md).
    e["contact_radii"] = radii;
    int n_doors = 0;
    for (const auto& o : s.planner.objects)
      if (o.kind == planner::ObjectKind::kDoor) ++n_doors, door_ids.push_back(o.id);
    if (n_doors > 1) {
      // Several doors: every door of the world file (the simulator's convention, mirrored by the estimator; ids
      // are the world's object indices = the scenario's, MakeWorld keeps the order).
      e["world"] = world_file;
      e["doors"] = door_ids;
    } else {
      for (const auto& o : s.planner.objects) {
        if (o.kind != planner::ObjectKind::kDoor) continue;
        // One door: the planner's model of it, in the planner's convention (robot on the +y_O side of the panel;
        // /alma/object_state carries this convention).
        YAML::Node door;
        door["enabled"] = true;
        door["name"] = o.id;
        AddDoorDescription(door, o, "hinge_position", 1.0);
        door["contact_gap"] = gaps.size() > 0 ? gaps[0].as<double>() : 0.045;
        // The simulated panel's friction (the world's robot friction is 1.0): it resolves the elbow's push, which
        // the two shoulder torques see only in part (docs/estimator.md).
        door["friction"] = settings.door_friction;
        e["door"] = door;
      }
    }
    control["components"].push_back(component("estimator", "estimator", e, true));
    YAML::Node p;
    p["scenario"] = s.file;
    YAML::Node set(YAML::NodeType::Sequence);
    for (const auto& o : overrides) set.push_back(o);
    p["set"] = set;
    p["threads"] = s.run.threads;
    control["components"].push_back(component("planner", "planner", p, true));
    YAML::Node w;
    w["rate_hz"] = settings.wbc_rate_hz;
    w["mode"] = settings.wbc_mode;
    w["use_feedback"] = settings.wbc_feedback;
    if (settings.lockstep) w["command_qos"] = "lockstep_command";  // as the joint driver's
    w["urdf"] = s.planner.urdf_path;
    YAML::Node frames(YAML::NodeType::Sequence), dofs(YAML::NodeType::Sequence);
    for (const auto& f : s.planner.manipulation_frames) frames.push_back(f);
    for (const auto& o : s.planner.objects) dofs.push_back(o.Dofs());
    w["manipulation_frames"] = frames;
    w["object_dofs"] = dofs;
    if (s.planner.weights.arm_joint_acceleration > 0.0)  // the robot's arm joint count (reads the URDF only then)
      w["previous_arm_velocities"] = planner::PreviousArmVelocityCount(
          model::Model::FromUrdfFile(s.planner.urdf_path, model::ModelOptions::AlmaC()), s.planner);
    // Balls held at start: the WBC lets go at the control rate, at the best instant of the throw shortly before the
    // plan's release (docs/wbc.md, "Release timing"). The multi-phase baseline keeps its fixed switching time.
    if (s.planner.contact_model == planner::ContactModel::kComplementarity) {
      YAML::Node objects(YAML::NodeType::Sequence), holders(YAML::NodeType::Sequence), names(YAML::NodeType::Sequence),
          heights(YAML::NodeType::Sequence);
      for (size_t j = 0; j < s.planner.objects.size(); ++j) {
        const auto& o = s.planner.objects[j];
        if (o.kind != planner::ObjectKind::kBall || o.attached_to.empty()) continue;
        objects.push_back(static_cast<int>(j));
        holders.push_back(o.attached_to);
        names.push_back(o.id);
        heights.push_back(o.ball.radius);  // the ball's centre touches flat ground at its radius
      }
      if (objects.size() > 0) {
        w["release_objects"] = objects;
        w["release_frames"] = holders;
        w["release_names"] = names;
        w["release_landing_heights"] = heights;
      }
    }
    control["components"].push_back(component("wbc", "wbc", w, true));
  }
  launch["processes"].push_back(sim_process);
  launch["processes"].push_back(control);
  return launch;
}

}  // namespace alma::scenario
