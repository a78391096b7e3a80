// EstimatorComponent: adapts Imu/JointState to the DDS-free StateEstimator and ObjectEstimator, publishes
// RobotState/ObjectState (or republishes the simulator's truth with use_ground_truth).
#include "alma/estimator/estimator_component.hpp"
#include "alma/runtime/param_paths.hpp"

#include "alma/paths/data_dir.hpp"
#include "alma/runtime/params.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace alma::estimator {

namespace {

constexpr int kEndEffectorContact = 4;  // ARM_EE in RobotState.contact (docs/notation.md)
constexpr int kElbowContact = 5;        // ARM_ELBOW

/// Reads a number of a world-file object; `what` names the file and the element in errors.
double WorldNumber(const YAML::Node& object, const char* key, double fallback, const std::string& what) {
  const YAML::Node n = object[key];
  if (!n) return fallback;
  try {
    return n.as<double>();
  } catch (const YAML::Exception&) {
    throw std::invalid_argument(what + "." + key + ": expected a number");
  }
}

/// One door of a sim world file (docs/sim.md), angles as in the file (the simulator's convention).
struct WorldDoor {
  uint32_t index = 0;  ///< position in the file's `objects` list (every kind counted): the ObjectEntry id
  std::string name;
  double friction = 0.0;  ///< robot-panel Coulomb coefficient: the panel's times the robot's (Bullet's rule)
  planner::DoorParameters parameters;
  double initial_angle = 0.0;
};

/// Every door of a sim world file, in file order. Throws std::invalid_argument naming the file/key for malformed
/// entries.
std::vector<WorldDoor> LoadWorldDoors(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("estimator parameter 'world': cannot read '" + path + "': " + e.what());
  }
  std::vector<WorldDoor> doors;
  const double robot_friction =
      root["robot"] && root["robot"].IsMap() ? WorldNumber(root["robot"], "friction", 1.0, path + ": robot") : 1.0;
  const YAML::Node objects = root["objects"];
  if (!objects) return doors;
  if (!objects.IsSequence()) throw std::invalid_argument(path + ": key 'objects': expected a list");
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const YAML::Node o = objects[i];
    if (!o["kind"] || o["kind"].as<std::string>() != "door") continue;
    const std::string what = path + ": objects[" + std::to_string(i) + "]";
    WorldDoor w;
    w.index = static_cast<uint32_t>(i);
    w.name = o["name"] ? o["name"].as<std::string>() : "door";
    planner::DoorParameters& d = w.parameters;
    const YAML::Node pos = o["position"];
    if (!pos || !pos.IsSequence() || pos.size() != 3) {
      throw std::invalid_argument(what + ".position: expected a list of 3 numbers (hinge position)");
    }
    for (int k = 0; k < 3; ++k) d.hinge_position[k] = pos[k].as<double>();
    d.yaw = WorldNumber(o, "yaw", d.yaw, what);
    d.width = WorldNumber(o, "width", d.width, what);
    d.height = WorldNumber(o, "height", d.height, what);
    d.thickness = WorldNumber(o, "thickness", d.thickness, what);
    d.mass = WorldNumber(o, "mass", d.mass, what);
    d.stiffness = WorldNumber(o, "stiffness", d.stiffness, what);
    d.damping = WorldNumber(o, "damping", d.damping, what);
    d.rest_angle = WorldNumber(o, "rest_angle", d.rest_angle, what);
    w.initial_angle = WorldNumber(o, "initial_angle", 0.0, what);
    w.friction = WorldNumber(o, "friction", 0.8, what) * robot_friction;  // docs/sim.md defaults: 0.8 and 1.0
    if (!(d.width > 0.0) || !(d.mass > 0.0) || !(d.thickness > 0.0)) {
      throw std::invalid_argument(what + ": width, mass and thickness must be > 0");
    }
    if (!(w.friction >= 0.0) || !std::isfinite(w.friction)) {
      throw std::invalid_argument(what + ".friction: expected a finite number >= 0 (times robot.friction)");
    }
    if (w.name.size() >= msg::FRAME_ID_LEN) {
      throw std::invalid_argument(what + ".name: at most 23 characters, got '" + w.name + "'");
    }
    doors.push_back(std::move(w));
  }
  return doors;
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

}  // namespace

std::string EstimatorComponent::DefaultUrdf() { return alma::paths::DefaultRobotUrdf(); }

void EstimatorComponent::DeclareParams(runtime::ParamSchema& s) {
  const KalmanParameters k;
  const EstimatorParameters e;
  s.String("urdf").Default("").Doc("robot URDF (empty: config/robot/alma_c.urdf)");
  s.Double("rate_hz").Default(400.0).Range(10, 5000)
      .Doc("loop rate; one filter update per new Imu sample, over the time between Imu stamps");
  s.Bool("use_ground_truth").Default(false).Doc("republish /alma/sim/truth/* instead of estimating (A/B tests)");
  s.String("imu_topic").Default("/alma/imu");
  s.String("joint_state_topic").Default("/alma/joint_state");
  s.String("truth_robot_topic").Default("/alma/sim/truth/robot");
  s.String("truth_objects_topic").Default("/alma/sim/truth/objects");
  s.String("robot_state_topic").Default("/alma/robot_state");
  s.String("object_state_topic").Default("/alma/object_state");
  s.Double("process_position_noise").Default(k.process_position_noise).Range(0, 10).Doc("m/sqrt(s)");
  s.Double("process_velocity_noise").Default(k.process_velocity_noise).Range(1e-9, 100).Doc("m/s/sqrt(s)");
  s.Double("process_foot_noise").Default(k.process_foot_noise).Range(1e-9, 10).Doc("m/sqrt(s)");
  s.Double("measurement_foot_position_noise").Default(k.measurement_foot_position_noise).Range(1e-9, 10).Doc("m");
  s.Double("measurement_foot_velocity_noise").Default(k.measurement_foot_velocity_noise).Range(1e-9, 100).Doc("m/s");
  s.Double("measurement_foot_height_noise").Default(k.measurement_foot_height_noise).Range(1e-9, 10).Doc("m");
  s.Double("swing_noise_scale").Default(k.swing_noise_scale).Range(0, 1e12).Doc("variance factor 1 + scale in swing");
  s.Double("contact_ramp_time").Default(k.contact_ramp_time).Range(0, 1).Doc("trust ramp after touch-down, s");
  s.Double("velocity_outlier_gate").Default(k.velocity_outlier_gate).Range(0, 1e6)
      .Doc("chi^2 (3 dof) gate on a stance foot's velocity innovation; 0: off");
  s.Double("ground_height").Default(0.03).Range(-10, 10).Doc("foot frame height on flat ground (foot radius), m");
  s.Double("foot_radius").Default(0.03).Range(0, 1).Doc("spherical foot radius for the rolling correction, m");
  s.String("contact_source").Default("schedule").OneOf({"schedule", "force"});
  s.String("truth_door_convention").Default("sim").OneOf({"sim", "planner"})
      .Doc("use_ground_truth: door angles on the truth topic turn about +z (the simulator's) or -z (the planner's)");
  s.IntList("contact").Default(runtime::ParamValue(std::vector<int64_t>{1, 1, 1, 1})).Size(4).Range(0, 1)
      .Doc("schedule: stance flags LF RF LH RH");
  s.Double("contact_force_threshold").Default(e.contact_force_threshold).Range(0, 1e4).Doc("force: stance if f_z > N");
  s.Double("contact_full_load_fraction").Default(e.contact_full_load_fraction).Range(0, 1)
      .Doc("force: a stance foot is fully trusted from this share of the feet's total normal force; 0: always");
  s.Int("convergence_updates").Default(e.convergence_updates).Range(0, 1000000);
  s.Double("convergence_velocity_std").Default(e.convergence_velocity_std).Range(1e-9, 100).Doc("m/s");
  s.Double("initial_base_x").Default(0.0).Range(-1e3, 1e3);
  s.Double("initial_base_y").Default(0.0).Range(-1e3, 1e3);
  s.String("manipulation_frame").Default("ARM_EE")
      .Doc("frame whose force drives the object estimate (empty: none); used when manipulation_frames is empty");
  s.StringList("manipulation_frames").Default(runtime::ParamValue(std::vector<std::string>{}))
      .Doc("candidate contact frames of the object estimate: arm frames (ARM_EE, ARM_ELBOW) and feet; empty: "
           "manipulation_frame");
  s.DoubleList("contact_gaps").Default(runtime::ParamValue(std::vector<double>{})).Range(0, 10)
      .Doc("contact gate per manipulation frame, m (empty: door.contact_gap for each)");
  s.DoubleList("contact_radii").Default(runtime::ParamValue(std::vector<double>{})).Range(0, 1)
      .Doc("sphere radius per manipulation frame, m: the door estimate keeps each sphere out of its panel "
           "(non-penetration (2.13)); empty: no such bound");
  s.Double("manipulation_force_threshold").Default(e.manipulation_force_threshold).Range(0, 1e4).Doc("N");
  s.Double("manipulation_observer_gain").Default(e.manipulation_observer_gain).Range(0, 1e4)
      .Doc("1/s, momentum observer of the arm's external torques (0: quasi-static)");
  s.Int("max_rejected_samples").Default(100).Range(1, 1000000).Doc("consecutive bad samples before a step error");
  // Open-loop door estimate (planner door model, thesis 3.1).
  s.String("world").Default("").Doc("sim world file: its doors (all, or those named in doors) replace door.*");
  s.StringList("doors").Default(runtime::ParamValue(std::vector<std::string>{}))
      .Doc("with world: names of the doors to estimate (empty: every door of the world file)");
  s.String("world_door_side").Default("auto").OneOf({"auto", "negative_y", "positive_y"})
      .Doc("with world: the side of each door's panel the robot pushes from (auto: where initial_base_x/y is)");
  s.Bool("door.enabled").Default(false);
  s.String("door.name").Default("door");
  s.DoubleList("door.hinge_position").Default(runtime::ParamValue(std::vector<double>{0, 0, 0})).Size(3)
      .Range(-1e3, 1e3);
  const planner::DoorParameters d;
  s.Double("door.yaw").Default(d.yaw).Range(-10, 10);
  s.Double("door.width").Default(d.width).Range(0.05, 10);
  s.Double("door.height").Default(d.height).Range(0.05, 10);
  s.Double("door.thickness").Default(d.thickness).Range(0.001, 1);
  s.Double("door.mass").Default(d.mass).Range(0.01, 1000);
  s.Double("door.stiffness").Default(d.stiffness).Range(0, 1e5);
  s.Double("door.damping").Default(d.damping).Range(0, 1e5);
  s.Double("door.rest_angle").Default(d.rest_angle).Range(-3.2, 3.2);
  s.Double("door.initial_angle").Default(0.0).Range(-3.2, 3.2);
  s.Double("door.contact_gap").Default(0.03).Range(0, 10)
      .Doc("contacts farther from the panel are ignored, m (every frame, unless contact_gaps)");
  s.Double("door.friction").Default(0.0).Range(0, 10)
      .Doc("robot-panel Coulomb coefficient; resolves a push the arm's torques see only in part (ARM_ELBOW)");
  s.String("door.integrator").Default("rk4").OneOf({"rk4", "semi_implicit_euler"});
}

void EstimatorComponent::OnConfigure(const runtime::Params& p) {
  const double rate = p.Get<double>("rate_hz");
  SetRate(rate);
  use_ground_truth_ = p.Get<bool>("use_ground_truth");
  max_rejected_ = p.Get<int>("max_rejected_samples");

  std::string urdf = runtime::ResolveParamPath(p.Get<std::string>("urdf"), p);
  if (urdf.empty()) urdf = DefaultUrdf();
  if (!std::ifstream(urdf).good()) {
    throw std::invalid_argument("estimator parameter 'urdf': cannot read '" + urdf + "'");
  }
  auto model = std::make_shared<const model::Model>(model::Model::FromUrdfFile(urdf, model::ModelOptions::AlmaC()));

  EstimatorParameters ep;
  KalmanParameters& k = ep.kalman;
  k.dt = 1.0 / rate;
  k.process_position_noise = p.Get<double>("process_position_noise");
  k.process_velocity_noise = p.Get<double>("process_velocity_noise");
  k.process_foot_noise = p.Get<double>("process_foot_noise");
  k.measurement_foot_position_noise = p.Get<double>("measurement_foot_position_noise");
  k.measurement_foot_velocity_noise = p.Get<double>("measurement_foot_velocity_noise");
  k.measurement_foot_height_noise = p.Get<double>("measurement_foot_height_noise");
  k.swing_noise_scale = p.Get<double>("swing_noise_scale");
  k.contact_ramp_time = p.Get<double>("contact_ramp_time");
  k.velocity_outlier_gate = p.Get<double>("velocity_outlier_gate");
  k.ground_height = p.Get<double>("ground_height");
  ep.foot_radius = p.Get<double>("foot_radius");
  ep.contact_source =
      p.Get<std::string>("contact_source") == "force" ? ContactSource::kForce : ContactSource::kSchedule;
  const auto flags = p.Get<std::vector<int64_t>>("contact");
  for (int i = 0; i < kNumFeet; ++i) schedule_[i] = flags[i] != 0;
  ep.contact_force_threshold = p.Get<double>("contact_force_threshold");
  ep.contact_full_load_fraction = p.Get<double>("contact_full_load_fraction");
  ep.convergence_updates = p.Get<int>("convergence_updates");
  ep.convergence_velocity_std = p.Get<double>("convergence_velocity_std");
  ep.initial_base_x = p.Get<double>("initial_base_x");
  ep.initial_base_y = p.Get<double>("initial_base_y");
  ep.manipulation_frame = p.Get<std::string>("manipulation_frame");
  ep.manipulation_frames = p.Get<std::vector<std::string>>("manipulation_frames");
  ep.manipulation_force_threshold = p.Get<double>("manipulation_force_threshold");
  ep.manipulation_observer_gain = p.Get<double>("manipulation_observer_gain");
  estimator_ = std::make_unique<StateEstimator>(model, ep);
  const int frames = estimator_->manipulation_count();
  // RobotState slots: ARM_EE (else the first other arm frame, e.g. a custom manipulation_frame) and ARM_ELBOW.
  ee_entry_ = elbow_entry_ = -1;
  for (int k = frames - 1; k >= 0; --k) {
    const std::string& name = estimator_->manipulation_frame_name(k);
    if (name == "ARM_EE") ee_entry_ = k;
    if (name == "ARM_ELBOW") elbow_entry_ = k;
  }
  for (int k = 0; k < frames && ee_entry_ < 0; ++k) {
    if (estimator_->manipulation_kind(k) == ManipulationFrameKind::kArm &&
        estimator_->manipulation_frame_name(k) != "ARM_ELBOW") {
      ee_entry_ = k;
    }
  }

  // Contact gate and sphere radius per manipulation frame.
  std::vector<std::string> frame_names;
  for (int k = 0; k < frames; ++k) frame_names.push_back(estimator_->manipulation_frame_name(k));
  auto one_per_frame = [&](const char* key, const std::vector<double>& values) {
    if (values.size() == static_cast<std::size_t>(frames)) return;
    throw std::invalid_argument(std::string("estimator parameter '") + key +
                                "': expected one value per manipulation frame (" + std::to_string(frames) + ": " +
                                JoinNames(frame_names) + "), got " + std::to_string(values.size()));
  };
  std::vector<double> gaps = p.Get<std::vector<double>>("contact_gaps");
  if (gaps.empty()) gaps.assign(static_cast<std::size_t>(frames), p.Get<double>("door.contact_gap"));
  one_per_frame("contact_gaps", gaps);
  const std::vector<double> radii = p.Get<std::vector<double>>("contact_radii");
  if (!radii.empty()) one_per_frame("contact_radii", radii);
  std::vector<MultiObjectEstimator::FrameGate> gates(static_cast<std::size_t>(frames));
  for (int k = 0; k < frames; ++k) {
    gates[k] = {estimator_->manipulation_kind(k), gaps[k], radii.empty() ? -1.0 : radii[k]};  // -1: no bound
  }

  // Doors: every (or every named) door of the world file, or the single door.* door.
  doors_.reset();
  door_ids_.clear();
  door_names_.clear();
  const auto integrator = p.Get<std::string>("door.integrator") == "rk4" ? ObjectIntegrator::kRk4
                                                                        : ObjectIntegrator::kSemiImplicitEuler;
  const std::string world = runtime::ResolveParamPath(p.Get<std::string>("world"), p);
  const auto wanted = p.Get<std::vector<std::string>>("doors");
  auto make_door = [&](const planner::DoorParameters& d, double initial_angle) {
    auto door = std::make_unique<ObjectEstimator>(planner::MakeDoor(d), 1.0 / rate, integrator);
    ObjectEstimator::Vector q(1), v(1);
    q[0] = initial_angle;
    v[0] = 0.0;
    door->Reset(q, v);
    return door;
  };
  if (!world.empty()) {
    std::vector<WorldDoor> all = LoadWorldDoors(world);
    if (all.empty()) throw std::invalid_argument("estimator parameter 'world': no door in '" + world + "'");
    std::vector<WorldDoor> chosen;
    if (wanted.empty()) {
      chosen = all;
    } else {
      std::vector<std::string> names;
      for (const auto& w : all) names.push_back(w.name);
      for (std::size_t i = 0; i < wanted.size(); ++i) {
        for (std::size_t j = 0; j < i; ++j) {
          if (wanted[j] == wanted[i]) {
            throw std::invalid_argument("estimator parameter 'doors': door '" + wanted[i] + "' is listed twice");
          }
        }
        bool found = false;
        for (const auto& w : all) {
          if (w.name != wanted[i]) continue;
          chosen.push_back(w);
          found = true;
          break;
        }
        if (!found) {
          throw std::invalid_argument("estimator parameter 'doors': no door '" + wanted[i] + "' in '" + world +
                                      "' (its doors: " + JoinNames(names) + ")");
        }
      }
    }
    if (chosen.size() > static_cast<std::size_t>(MultiObjectEstimator::kMaxObjects)) {
      throw std::invalid_argument("estimator parameter 'world': at most " +
                                  std::to_string(MultiObjectEstimator::kMaxObjects) + " doors are estimated, '" +
                                  world + "' has " + std::to_string(chosen.size()) + " (select some with 'doors')");
    }
    const std::string side = p.Get<std::string>("world_door_side");
    const Eigen::Vector3d robot(ep.initial_base_x, ep.initial_base_y, 0.0);
    doors_ = std::make_unique<MultiObjectEstimator>(gates);
    for (WorldDoor& w : chosen) {
      // The simulator's door turns about +z (docs/sim.md), the planner's about -z (R_IO = Rz(yaw - theta)): with
      // the same hinge and yaw, theta_planner = -theta_sim gives the same panel and the same dynamics
      // (Q = (d x f)_z). Published angles are in the planner's convention (/alma/object_state is what the planner
      // consumes; compare with the truth as -theta_sim).
      w.parameters.rest_angle = -w.parameters.rest_angle;
      auto door = make_door(w.parameters, -w.initial_angle);
      // The robot's side of the panel: hand-written sim worlds put it on -y_O (config/worlds/alma_c_door.yaml),
      // worlds written from a scenario on +y_O (the planner's convention); auto takes the side of the initial base.
      const bool mirrored = side == "auto" ? !(door->ObjectFrameCoordinates(robot).y() > 0.0) : side == "negative_y";
      door->SetMirroredContactSide(mirrored);
      door->SetContactFriction(w.friction);
      doors_->AddObject(std::move(door));
      door_ids_.push_back(w.index);
      door_names_.push_back(w.name);
    }
  } else if (!wanted.empty()) {
    throw std::invalid_argument("estimator parameter 'doors': needs 'world' (without it the door.* door is the only "
                                "one)");
  } else if (p.Get<bool>("door.enabled")) {
    const std::string name = p.Get<std::string>("door.name");
    if (name.size() >= msg::FRAME_ID_LEN) {
      throw std::invalid_argument("estimator parameter 'door.name': at most 23 characters, got '" + name + "'");
    }
    planner::DoorParameters d;
    const auto h = p.Get<std::vector<double>>("door.hinge_position");
    d.hinge_position = Eigen::Vector3d(h[0], h[1], h[2]);
    d.yaw = p.Get<double>("door.yaw");
    d.width = p.Get<double>("door.width");
    d.height = p.Get<double>("door.height");
    d.thickness = p.Get<double>("door.thickness");
    d.mass = p.Get<double>("door.mass");
    d.stiffness = p.Get<double>("door.stiffness");
    d.damping = p.Get<double>("door.damping");
    d.rest_angle = p.Get<double>("door.rest_angle");
    doors_ = std::make_unique<MultiObjectEstimator>(gates);
    auto door = make_door(d, p.Get<double>("door.initial_angle"));  // planner convention, robot on +y_O
    door->SetContactFriction(p.Get<double>("door.friction"));
    doors_->AddObject(std::move(door));
    door_ids_.push_back(0);
    door_names_.push_back(name);
  }
  door_sign_ = p.Get<std::string>("truth_door_convention") == "sim" ? -1.0 : 1.0;

  auto& part = participant();
  if (use_ground_truth_) {
    truth_robot_sub_ = std::make_unique<runtime::Subscription<msg::RobotState>>(
        part, TopicName(p.Get<std::string>("truth_robot_topic")), runtime::QosProfile::kState);
    truth_objects_sub_ = std::make_unique<runtime::Subscription<msg::ObjectState>>(
        part, TopicName(p.Get<std::string>("truth_objects_topic")), runtime::QosProfile::kState);
  } else {
    imu_sub_ = std::make_unique<runtime::Subscription<msg::Imu>>(part, TopicName(p.Get<std::string>("imu_topic")),
                                                                 runtime::QosProfile::kSensor);
    joint_sub_ = std::make_unique<runtime::Subscription<msg::JointState>>(
        part, TopicName(p.Get<std::string>("joint_state_topic")), runtime::QosProfile::kSensor);
  }
  robot_pub_ = std::make_unique<runtime::Publisher<msg::RobotState>>(
      part, TopicName(p.Get<std::string>("robot_state_topic")), runtime::QosProfile::kState);
  object_pub_ = std::make_unique<runtime::Publisher<msg::ObjectState>>(
      part, TopicName(p.Get<std::string>("object_state_topic")), runtime::QosProfile::kState);
  last_imu_seq_ = last_imu_stamp_ = last_truth_seq_ = last_truth_objects_seq_ = ~0ull;
  seq_ = object_seq_ = 0;
  rejected_in_a_row_ = 0;
}

void EstimatorComponent::OnCleanup() {
  imu_sub_.reset();
  joint_sub_.reset();
  truth_robot_sub_.reset();
  truth_objects_sub_.reset();
  robot_pub_.reset();
  object_pub_.reset();
  estimator_.reset();
  doors_.reset();
}

runtime::StepStatus EstimatorComponent::StepTruth(const runtime::StepContext&) {
  if (truth_robot_sub_->Latest(robot_) && robot_.header().seq() != last_truth_seq_) {
    last_truth_seq_ = robot_.header().seq();
    if (!robot_pub_->Publish(robot_)) return runtime::StepStatus::Error(2, "RobotState publish refused");
  }
  if (truth_objects_sub_->Latest(objects_) && objects_.header().seq() != last_truth_objects_seq_) {
    last_truth_objects_seq_ = objects_.header().seq();
    // Simulated doors turn about +z, the planner's about -z: republish them in the planner's convention.
    for (uint32_t i = 0; door_sign_ < 0 && i < std::min<uint32_t>(objects_.count(), msg::MAX_OBJECTS); ++i) {
      auto& e = objects_.objects()[i];
      if (e.kind() != msg::OBJECT_KIND_DOOR) continue;
      e.q()[0] = -e.q()[0];
      e.v()[0] = -e.v()[0];
    }
    if (!object_pub_->Publish(objects_)) return runtime::StepStatus::Error(3, "ObjectState publish refused");
  }
  return runtime::StepStatus::Ok();
}

runtime::StepStatus EstimatorComponent::Step(const runtime::StepContext& step) {
  if (use_ground_truth_) return StepTruth(step);
  if (!imu_sub_->Latest(imu_) || !joint_sub_->Latest(joints_)) return runtime::StepStatus::Ok();  // no input yet
  if (imu_.header().seq() == last_imu_seq_ && imu_.header().stamp_ns() == last_imu_stamp_) {
    return runtime::StepStatus::Ok();  // no new IMU sample: nothing to integrate
  }
  // Integrate over the data time between two IMU samples (sim time in a lockstep simulation); the nominal
  // 1 / rate_hz for the first sample or a stamp jump outside (0, 0.1] s.
  const uint64_t stamp = imu_.header().stamp_ns();
  double dt = 0.0;
  if (last_imu_stamp_ != ~0ull && stamp > last_imu_stamp_) dt = 1e-9 * static_cast<double>(stamp - last_imu_stamp_);
  if (dt > 0.1) dt = 0.0;
  last_imu_seq_ = imu_.header().seq();
  last_imu_stamp_ = stamp;

  const auto& o = imu_.orientation();
  imu_sample_.orientation = Eigen::Quaterniond(o[3], o[0], o[1], o[2]);  // message order (x, y, z, w)
  imu_sample_.angular_velocity = Eigen::Vector3d(imu_.angular_velocity()[0], imu_.angular_velocity()[1],
                                                 imu_.angular_velocity()[2]);
  imu_sample_.linear_acceleration = Eigen::Vector3d(
      imu_.linear_acceleration()[0], imu_.linear_acceleration()[1], imu_.linear_acceleration()[2]);
  imu_sample_.orientation_valid = imu_.orientation_valid();
  for (int i = 0; i < kNumJoints; ++i) {
    joint_sample_.q[i] = joints_.q()[i];
    joint_sample_.qd[i] = joints_.qd()[i];
    joint_sample_.tau[i] = joints_.tau()[i];
  }
  const EstimatorStatus status = estimator_->Update(imu_sample_, joint_sample_, schedule_, dt);
  if (status != EstimatorStatus::kOk) {
    // A bad sample is skipped (state unchanged); a persistent failure is an error of the component.
    if (++rejected_in_a_row_ >= max_rejected_) {
      return runtime::StepStatus::Error(1, "estimator rejected max_rejected_samples Imu/JointState samples in a row");
    }
    return runtime::StepStatus::Ok();
  }
  rejected_in_a_row_ = 0;
  FillRobotState(joints_, imu_.header().stamp_ns());
  if (!robot_pub_->Publish(robot_)) return runtime::StepStatus::Error(2, "RobotState publish refused");

  if (doors_) {
    const EstimatedState& s = estimator_->state();
    if (doors_->Step(s.manipulation.data(), s.manipulation_count, dt) == EstimatorStatus::kOk) {
      FillObjectState(imu_.header().stamp_ns());
      if (!object_pub_->Publish(objects_)) return runtime::StepStatus::Error(3, "ObjectState publish refused");
    }
  }
  return runtime::StepStatus::Ok();
}

void EstimatorComponent::FillRobotState(const msg::JointState& joints, uint64_t stamp_ns) {
  const EstimatedState& s = estimator_->state();
  runtime::FillHeader(robot_.header(), stamp_ns, seq_++, "world");
  for (int i = 0; i < 3; ++i) {
    robot_.base_position()[i] = s.base_position[i];
    robot_.base_linear_velocity()[i] = s.base_linear_velocity[i];
    robot_.base_angular_velocity()[i] = s.base_angular_velocity[i];
  }
  const auto& c = s.base_orientation.coeffs();  // (x, y, z, w)
  for (int i = 0; i < 4; ++i) robot_.base_orientation()[i] = c[i];
  for (int i = 0; i < kNumJoints; ++i) {
    robot_.q()[i] = joints.q()[i];
    robot_.qd()[i] = joints.qd()[i];
    robot_.tau()[i] = joints.tau()[i];
  }
  for (int i = 0; i < 6; ++i) robot_.contact()[i] = false;
  for (int i = 0; i < 18; ++i) robot_.contact_force()[i] = 0.0;
  for (int i = 0; i < kNumFeet; ++i) {
    robot_.contact()[i] = s.contact[i];
    for (int j = 0; j < 3; ++j) robot_.contact_force()[3 * i + j] = s.contact_force[i][j];
  }
  const int slots[2] = {kEndEffectorContact, kElbowContact};
  const int entries[2] = {ee_entry_, elbow_entry_};
  for (int k = 0; k < 2; ++k) {
    if (entries[k] < 0) continue;
    const ManipulationContact& c = s.manipulation[entries[k]];
    robot_.contact()[slots[k]] = c.contact;
    for (int j = 0; j < 3; ++j) robot_.contact_force()[3 * slots[k] + j] = c.force[j];
  }
  robot_.valid(s.converged);
}

void EstimatorComponent::FillObjectState(uint64_t stamp_ns) {
  runtime::FillHeader(objects_.header(), stamp_ns, object_seq_++, "world");
  const int count = std::min<int>(doors_->Count(), static_cast<int>(msg::MAX_OBJECTS));
  objects_.count(static_cast<uint32_t>(count));
  for (int i = 0; i < count; ++i) {
    msg::ObjectEntry& e = objects_.objects()[i];
    e.id(door_ids_[i]);  // the object's index in the scenario/world file (what the planner and the runner match)
    e.kind(msg::OBJECT_KIND_DOOR);
    e.name().fill('\0');
    std::memcpy(e.name().data(), door_names_[i].data(), door_names_[i].size());
    e.nq(1);
    e.nv(1);
    e.q().fill(0.0);
    e.v().fill(0.0);
    e.q()[0] = doors_->object(i).q()[0];  // the planner's convention (what the planner consumes), for world doors too
    e.v()[0] = doors_->object(i).v()[0];
    e.estimated(true);
  }
}

}  // namespace alma::estimator
