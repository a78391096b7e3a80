// Scenario files: the built-ins load, overrides apply, bad files and bad overrides are clear errors.
#include "alma/planner/scenario.hpp"

#include "alma/model/model.hpp"
#include "alma/planner/contact_implicit_problem.hpp"
#include "alma/planner/plan_runner.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace alma::planner {
namespace {

std::string Write(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("alma_scenario_test_" + name + ".yaml");
  std::ofstream(path) << text;
  return path.string();
}

const char* kDoor = R"(
name: test_door
robot: {urdf: config/robot/alma_c.urdf}
objects:
  - {id: door, kind: door, mass: 8, hinge_position: [0.9, -0.45, 0], yaw: 1.5708, stiffness: 0, target: [0.5]}
planner: {horizon: 1.0, dt: 0.02, contacts: [ARM_EE]}
run: {duration: 2.0}
criteria:
  - {name: door_angle, metric: object_final_error, object: door, threshold: 0.05}
)";

void ExpectError(const std::string& file, const std::vector<std::string>& overrides, const std::string& needle) {
  try {
    LoadScenario(file, overrides);
    FAIL() << "expected an error containing '" << needle << "'";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Scenario, LoadsAndAppliesOverrides) {
  const std::string file = Write("ok", kDoor);
  Scenario s = LoadScenario(file, {"objects.door.stiffness=5", "planner.horizon=0.8", "objects.0.target=[1.5]",
                                   "planner.constraints.door_frame=false"});
  EXPECT_FALSE(s.planner.constraints.door_frame);
  ASSERT_EQ(s.planner.objects.size(), 1u);
  EXPECT_DOUBLE_EQ(s.planner.objects[0].door.stiffness, 5.0);
  EXPECT_DOUBLE_EQ(s.planner.horizon, 0.8);
  EXPECT_DOUBLE_EQ(s.planner.objects[0].target_position[0], 1.5);
  EXPECT_EQ(s.criteria.size(), 1u);
}

TEST(Scenario, BadValuesNameFileKeyAndExpectation) {
  const std::string file = Write("bad", kDoor);
  ExpectError(file, {"objects.door.mass=-1"}, "objects[0].mass: must be > 0");
  ExpectError(file, {"objects.door.colour=red"}, "objects[0].colour: unknown key");
  ExpectError(file, {"objects.window.mass=1"}, "no entry 'window'");
  ExpectError(file, {"planner.horizon=abc"}, "planner.horizon: expected a number, got 'abc'");
  ExpectError(file, {"planner.dt=5"}, "planner.dt: value 5 out of range");
  ExpectError(file, {"objects.door.kind=window"}, "unknown object kind 'window'");
  ExpectError(file, {"stiffness"}, "expected key=value");
  ExpectError(file, {"planner.constraint.door_frame=false"}, "planner.constraint: unknown key");
  ExpectError(file, {"planer.horizon=1"}, "planer: unknown key");
  ExpectError(file, {"robot.urdf=missing.urdf"}, "robot.urdf: file 'missing.urdf' does not exist");
  ExpectError(file, {"planner.gait=gallop"}, "unknown gait 'gallop'");
  ExpectError(file, {"objects.door.target_speed=-0.5"}, "objects[0].target_speed: value -0.5 out of range");
  ExpectError("no_such_scenario", {}, "no built-in scenario of that name");
}

// Issue #4 acceptance: bad config (unknown contact frame, object without mass, inconsistent dimensions) is a clear
// error naming what and where: at load time when the file alone shows it, when the problem is built otherwise.
TEST(Scenario, ObjectWithoutMassIsAClearError) {
  const std::string file = Write("no_mass", R"(
name: no_mass
objects:
  - {id: door, kind: door, hinge_position: [0.9, -0.45, 0], target: [0.5]}
planner: {contacts: [ARM_EE]}
)");
  ExpectError(file, {}, "objects[0].mass: missing required key");
  const std::string ball = Write("ball_no_mass", R"(
name: ball_no_mass
objects:
  - {id: ball, kind: ball, radius: 0.05, target: [1, 0, 0.05]}
)");
  ExpectError(ball, {}, "objects[0].mass: missing required key");
  ExpectError(Write("ok2", kDoor), {"objects.door.mass=0"}, "objects[0].mass: must be > 0");
}

TEST(Scenario, InconsistentDimensionsAreClearErrors) {
  const std::string file = Write("dims", kDoor);
  ExpectError(file, {"objects.door.target=[0.5,0.2]"}, "objects[0].target: expected 1 numbers, got 2");
  ExpectError(file, {"objects.door.initial=[0,0,0]"}, "objects[0].initial: expected 1 numbers, got 3");
  ExpectError(file, {"robot.base_position=[0,0]"}, "robot.base_position: expected 3 numbers, got 2");
  ExpectError(file, {"planner.contact_radii=[0.02,0.03]"},
              "planner.contact_radii: expected one radius per entry of planner.contacts (1)");
  const std::string ball = Write("ball_dims", R"(
name: ball_dims
objects:
  - {id: ball, kind: ball, mass: 0.5, target: [1.6, 0.05]}
)");
  ExpectError(ball, {}, "objects[0].target: expected 3 numbers, got 2");
}

TEST(Scenario, UnknownContactFrameIsAClearErrorWhenTheProblemIsBuilt) {
  const Scenario s = LoadScenario(Write("frame", kDoor), {"planner.contacts=[ARM_EE,LF_TOE]"});
  auto model = std::make_shared<const model::Model>(
      model::Model::FromUrdfFile(s.planner.urdf_path, model::ModelOptions::AlmaC()));
  try {
    ContactImplicitProblem problem(model, ResolveRobotDefaults(*model, s.planner));
    FAIL() << "expected an error naming LF_TOE";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("manipulation contact frame 'LF_TOE' does not exist"), std::string::npos)
        << e.what();
  }
  // The robot's joint list must match the model.
  const Scenario j = LoadScenario(Write("joints", kDoor), {"robot.joints=[0,0,0]"});
  try {
    ContactImplicitProblem problem(model, ResolveRobotDefaults(*model, j.planner));
    FAIL() << "expected an error about the joint count";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("nominal_joints has 3 entries, the robot has 18 joints"), std::string::npos)
        << e.what();
  }
}

// A custom mode schedule (2.9) from the file: a crawl that lifts one foot at a time.
TEST(Scenario, CustomGaitScheduleFromTheFile) {
  const std::string crawl = R"(
name: crawl
robot: {urdf: config/robot/alma_c.urdf}
planner:
  horizon: 1.0
  dt: 0.02
  gait:
    swing_height: 0.05
    phases:
      - {stance: [0, 1, 1, 1], duration: 0.3}
      - {stance: [1, 1, 1, 1], duration: 0.1}
      - {stance: [1, 1, 1, 0], duration: 0.3}
      - {stance: [1, 1, 1, 1], duration: 0.1}
run: {duration: 1.0}
)";
  const Scenario s = LoadScenario(Write("crawl", crawl));
  ASSERT_EQ(s.planner.gait_phases.size(), 4u);
  EXPECT_EQ(s.planner.gait, "custom");
  EXPECT_DOUBLE_EQ(s.planner.gait_swing_height, 0.05);
  auto model = std::make_shared<const model::Model>(
      model::Model::FromUrdfFile(s.planner.urdf_path, model::ModelOptions::AlmaC()));
  const ContactImplicitProblem problem(model, ResolveRobotDefaults(*model, s.planner));
  EXPECT_EQ(problem.Stance(0.1), (StanceFlags{false, true, true, true}));
  EXPECT_EQ(problem.Stance(0.35), (StanceFlags{true, true, true, true}));
  EXPECT_EQ(problem.Stance(0.5), (StanceFlags{true, true, true, false}));
  EXPECT_EQ(problem.Stance(0.9), (StanceFlags{false, true, true, true}));  // periodic: 0.8 s
  // Bad schedules name the entry.
  std::string bad = crawl;
  bad.replace(bad.find("[0, 1, 1, 1]"), 12, "[0, 2, 1, 1]");
  ExpectError(Write("crawl_bad", bad), {}, "planner.gait.phases[0].stance: expected 0 (swing) or 1 (stance) per foot");
  std::string no_duration = crawl;
  no_duration.replace(no_duration.find(", duration: 0.3}"), 16, "}");
  ExpectError(Write("crawl_nodur", no_duration), {}, "planner.gait.phases[0].duration: missing required key");
  std::string empty = R"(
name: crawl
robot: {urdf: config/robot/alma_c.urdf}
planner: {gait: {phases: []}}
)";
  ExpectError(Write("crawl_empty", empty), {}, "planner.gait.phases: expected a non-empty list");
}

TEST(Scenario, BuiltinsLoad) {
  const auto names = BuiltinScenarios();
  EXPECT_FALSE(names.empty());
  for (const auto& name : names) EXPECT_NO_THROW(LoadScenario(name)) << name;
}

}  // namespace
}  // namespace alma::planner
