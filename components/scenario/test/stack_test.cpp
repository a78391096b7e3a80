// World and launch generation from scenario files (no DDS, no Bullet).
#include "alma/scenario/stack.hpp"
#include "alma/scenario/suite.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

using namespace alma;

namespace {
planner::Scenario Load(const std::vector<std::string>& overrides = {}) {
  return planner::LoadScenario("door_push_arm", overrides);
}
}  // namespace

TEST(Stack, WorldMirrorsThePlannersDoorAndPose) {
  const auto s = Load({"objects.door.stiffness=5", "objects.door.initial=[0.1]", "robot.base_position=[0.1,0.2,0]"});
  const model::Model model = model::Model::FromUrdfFile(s.planner.urdf_path, model::ModelOptions::AlmaC());
  const auto config = scenario::ResolvedConfig(s, model);
  const auto settings = scenario::ReadStackSettings(s);
  const YAML::Node w = scenario::MakeWorld(s, config, settings);
  ASSERT_EQ(w["objects"].size(), 1u);
  const YAML::Node d = w["objects"][0];
  EXPECT_EQ(d["kind"].as<std::string>(), "door");
  EXPECT_EQ(d["name"].as<std::string>(), "door");
  const auto& door = s.planner.objects[0].door;
  for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(d["position"][i].as<double>(), door.hinge_position[i]);
  EXPECT_DOUBLE_EQ(d["yaw"].as<double>(), door.yaw);
  EXPECT_DOUBLE_EQ(d["stiffness"].as<double>(), 5.0);
  EXPECT_DOUBLE_EQ(d["mass"].as<double>(), door.mass);
  EXPECT_DOUBLE_EQ(d["initial_angle"].as<double>(), -0.1);  // theta_sim = -theta_planner
  EXPECT_LT(d["range"][0].as<double>(), -1.5);                // opening is negative in the simulator
  EXPECT_DOUBLE_EQ(w["robot"]["base_position"][0].as<double>(), 0.1);
  EXPECT_DOUBLE_EQ(w["robot"]["base_position"][1].as<double>(), 0.2);
  EXPECT_DOUBLE_EQ(w["robot"]["initial_joints"]["ARM_EL_FLE"].as<double>(), config.nominal_joints[14]);
  EXPECT_DOUBLE_EQ(scenario::PlannerCoordinate(planner::ObjectKind::kDoor, 0, -0.3), 0.3);
}

TEST(Stack, LaunchRunsControlOnTheSimulationClock) {
  const std::vector<std::string> overrides{"objects.door.target=[1.5]"};
  const auto s = Load(overrides);
  const auto settings = scenario::ReadStackSettings(s);
  const YAML::Node l = scenario::MakeLaunch(s, overrides, "/tmp/world.yaml", settings);
  ASSERT_EQ(l["processes"].size(), 2u);
  const YAML::Node sim = l["processes"][0]["components"][0];
  EXPECT_EQ(sim["params"]["mode"].as<std::string>(), "lockstep");
  EXPECT_EQ(sim["params"]["lockstep_participants"][0].as<std::string>(), "control");
  const YAML::Node control = l["processes"][1];
  EXPECT_EQ(control["name"].as<std::string>(), "control");
  ASSERT_EQ(control["components"].size(), 3u);
  for (const auto& c : control["components"]) EXPECT_EQ(c["clock"].as<std::string>(), "sim");
  const YAML::Node planner = control["components"][1]["params"];
  EXPECT_EQ(planner["set"][0].as<std::string>(), "objects.door.target=[1.5]");
  const YAML::Node wbc = control["components"][2]["params"];
  EXPECT_EQ(wbc["manipulation_frames"][0].as<std::string>(), "ARM_EE");
  EXPECT_EQ(wbc["object_dofs"][0].as<int>(), 1);
}

TEST(Stack, DefaultCriteriaUseTheFullStackTolerance) {
  const auto settings = scenario::ReadStackSettings(Load());
  bool angle = false, estimate = false;
  for (const auto& c : settings.criteria) {
    if (c.metric == "object_final_error") {
      angle = true;
      EXPECT_DOUBLE_EQ(c.threshold, 0.1);
    }
    if (c.metric == "estimate_error_max_rel") {
      estimate = true;
      EXPECT_DOUBLE_EQ(c.threshold, 0.15);
    }
  }
  EXPECT_TRUE(angle);
  EXPECT_TRUE(estimate);
}

TEST(Stack, BadSimSettingsNameTheKey) {
  auto expect_error = [](const std::string& set, const std::string& key) {
    try {
      scenario::ReadStackSettings(Load({set}));
      FAIL() << set;
    } catch (const planner::ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  expect_error("run.sim.mode=fast", "run.sim.mode");
  expect_error("run.sim.wbc.rate_hz=5", "run.sim.wbc.rate_hz");
  expect_error("run.sim.estimator=magic", "run.sim.estimator");
  expect_error("run.sim.backend=ethercat", "run.sim.backend");
}

TEST(Stack, CanBackendPutsTheEmulatorBetweenDriverAndSimulator) {
  const std::vector<std::string> overrides{"run.sim.backend=can"};
  const auto s = Load(overrides);
  const auto settings = scenario::ReadStackSettings(s);
  EXPECT_TRUE(settings.can_backend);
  const YAML::Node l = scenario::MakeLaunch(s, overrides, "/tmp/world.yaml", settings);
  const YAML::Node sim = l["processes"][0]["components"];
  ASSERT_EQ(sim.size(), 3u);
  EXPECT_EQ(sim[1]["type"].as<std::string>(), "can_emulator");
  EXPECT_EQ(sim[1]["params"]["mode"].as<std::string>(), "hil");
  EXPECT_EQ(sim[2]["params"]["backend"].as<std::string>(), "can");
  EXPECT_EQ(sim[2]["params"]["can"]["cycle"].as<std::string>(), "status");
}

TEST(Stack, FurtherComponentParametersAreMerged) {
  const std::vector<std::string> overrides{"run.sim.params.wbc.base_kp_lin=600"};
  const auto s = Load(overrides);
  const auto settings = scenario::ReadStackSettings(s);
  const YAML::Node l = scenario::MakeLaunch(s, overrides, "/tmp/world.yaml", settings);
  EXPECT_DOUBLE_EQ(l["processes"][1]["components"][2]["params"]["base_kp_lin"].as<double>(), 600.0);
  try {
    scenario::ReadStackSettings(Load({"run.sim.params.nobody.x=1"}));
    FAIL();
  } catch (const planner::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("run.sim.params.nobody"), std::string::npos) << e.what();
  }
}

TEST(Stack, FullStackOverridesComeBeforeTheCommandLine) {
  // door_push_arm's run.sim.set asks the full stack for a ramped door reference and slower arm joints.
  std::vector<std::string> all;
  const auto s = scenario::LoadFullStackScenario("door_push_arm", {"objects.door.target_speed=0.3"}, &all);
  ASSERT_GE(all.size(), 2u);
  EXPECT_EQ(all.back(), "objects.door.target_speed=0.3");  // the command line's, last: it wins
  EXPECT_DOUBLE_EQ(s.planner.objects[0].target_speed, 0.3);
  EXPECT_DOUBLE_EQ(s.planner.weights.arm_joint_velocity, 30.0);
  ASSERT_EQ(s.planner.manipulation_radii.size(), 1u);
  EXPECT_DOUBLE_EQ(s.planner.manipulation_radii[0], 0.025);
  const auto settings = scenario::ReadStackSettings(s);
  const YAML::Node l = scenario::MakeLaunch(s, all, "/tmp/world.yaml", settings);
  const YAML::Node planner_set = l["processes"][1]["components"][1]["params"]["set"];
  ASSERT_EQ(planner_set.size(), all.size());
  EXPECT_EQ(planner_set[0].as<std::string>(), all[0]);
  // The planner's own model (alma plan) does not see them.
  EXPECT_DOUBLE_EQ(Load().planner.objects[0].target_speed, 0.0);
}

TEST(Stack, EstimatorContactGatesFollowEachFramesObservability) {
  // A frame is a contact of the door estimate within its radius + 2 cm; the elbow, whose push two shoulder joints
  // see only in part, within its radius + 5 mm (an estimate driven by it ran ahead of the panel up to the gate).
  for (const auto& [name, frames, gaps] :
       std::vector<std::tuple<std::string, std::vector<std::string>, std::vector<double>>>{
           {"door_push_arm", {"ARM_EE"}, {0.045}},
           {"door_push_elbow", {"ARM_ELBOW"}, {0.05}},
           {"door_push_three_contacts", {"ARM_EE", "ARM_ELBOW", "LF_FOOT"}, {0.045, 0.05, 0.05}}}) {
    const auto s = scenario::LoadFullStackScenario(name, {}, nullptr);
    const YAML::Node l = scenario::MakeLaunch(s, {}, "/tmp/world.yaml", scenario::ReadStackSettings(s));
    const YAML::Node e = l["processes"][1]["components"][0]["params"];
    ASSERT_EQ(e["manipulation_frames"].size(), frames.size()) << name;
    for (size_t k = 0; k < frames.size(); ++k) {
      EXPECT_EQ(e["manipulation_frames"][k].as<std::string>(), frames[k]) << name;
      EXPECT_NEAR(e["contact_gaps"][k].as<double>(), gaps[k], 1e-12) << name << " " << frames[k];
    }
  }
}

TEST(Stack, BadFullStackOverridesNameTheKey) {
  auto expect_error = [](const std::vector<std::string>& set, const std::string& what) {
    try {
      scenario::LoadFullStackScenario("door_push_arm", set, nullptr);
      FAIL() << set.back();
    } catch (const planner::ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect_error({"run.sim.set=[no_equals_sign]"}, "run.sim.set[0]");
  expect_error({"run.sim.set=[objects.door.target_speed=-1]"}, "target_speed");
}

// Issue 9: scenario files that extend another, full-stack criteria, the suite file and the README block.
TEST(Stack, ExtendedScenarioMergesOverItsBase) {
  const planner::Scenario base = planner::LoadScenario("door_push_arm");
  const planner::Scenario s = planner::LoadScenario("door_push_ee_outside_frame");
  EXPECT_EQ(s.name, "door_push_ee_outside_frame");
  ASSERT_EQ(s.planner.objects.size(), 1u);
  EXPECT_DOUBLE_EQ(s.planner.objects[0].door.hinge_position.y(), 0.12);       // the file's own `set`
  EXPECT_DOUBLE_EQ(s.planner.objects[0].door.mass, base.planner.objects[0].door.mass);  // from the base
  EXPECT_DOUBLE_EQ(s.planner.horizon, base.planner.horizon);
  // Its run.sim replaces the base's full-stack overrides (lists replace) and criteria.
  const auto full = scenario::LoadFullStackScenario("door_push_ee_outside_frame", {}, nullptr);
  EXPECT_DOUBLE_EQ(full.planner.objects[0].position_weight, 1000.0);
  EXPECT_DOUBLE_EQ(full.planner.objects[0].door.frame_margin, 0.2);
  const auto settings = scenario::ReadStackSettings(full);
  bool found = false;
  for (const auto& c : settings.criteria) found = found || c.metric == "first_contact_edge_distance";
  EXPECT_TRUE(found);
}

TEST(Stack, CriteriaWithUnknownMetricsFramesOrWindowsAreErrors) {
  auto expect_error = [](const std::string& criterion, const std::string& what) {
    try {
      scenario::ReadStackSettings(Load({"run.sim.criteria=[" + criterion + "]"}));
      FAIL() << criterion;
    } catch (const planner::ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect_error("{metric: door_happiness, threshold: 1}", "unknown full-stack metric 'door_happiness'");
  expect_error("{metric: contact_impulse_share, contact: NOSE, threshold: 1}", "unknown contact frame 'NOSE'");
  expect_error("{metric: contact_impulse_share, contact: ARM_EE, threshold: 1, window: [3, 1]}", "window");
  const auto ok = scenario::ReadStackSettings(
      Load({"run.sim.criteria=[{metric: contact_impulse_share, contact: ARM_ELBOW, threshold: 0.5, window: [1, 2]}]"}));
  ASSERT_EQ(ok.criteria.size(), 1u);
  EXPECT_DOUBLE_EQ(ok.criteria[0].window_start, 1.0);
  EXPECT_DOUBLE_EQ(ok.criteria[0].window_end, 2.0);
}

TEST(Suite, BuiltinSuiteLoadsAndBadEntriesNameTheRun) {
  const auto entries = scenario::LoadSuite(scenario::SuitePath("chapter3"));
  ASSERT_FALSE(entries.empty());
  bool fast = false;
  for (const auto& e : entries) fast = fast || e.fast;
  EXPECT_TRUE(fast) << "the default test command needs a fast subset";
  const std::string file = ::testing::TempDir() + "/suite_bad.yaml";
  auto expect_error = [&](const std::string& text, const std::string& what) {
    std::ofstream(file) << text;
    try {
      scenario::LoadSuite(file);
      FAIL() << text;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect_error("runs: []", "non-empty list");
  expect_error("runs: [{id: a, scenario: no_such_scenario}]", "runs[0] (a)");
  expect_error("runs: [{id: a, scenario: door_push_arm, set: [objects.door.stiffness=-3]}]", "stiffness");
  expect_error("runs: [{id: a, scenario: door_push_arm}, {id: a, scenario: door_push_arm}]", "duplicate id 'a'");
  expect_error("runs: [{id: a, scenario: door_push_arm, speed: 3}]", "unknown key 'speed'");
  EXPECT_THROW(scenario::SuitePath("no_such_suite"), std::invalid_argument);
}

TEST(Suite, ResultsTableGoesBetweenTheMarkers) {
  scenario::SuiteResult r;
  r.entry.id = "door";
  r.entry.experiment = "3.1";
  r.entry.fast = true;
  r.exit_code = 0;
  r.metrics = nlohmann::json::parse(
      R"({"success": true, "criteria": [{"name": "door_angle_error", "value": 0.02, "threshold": 0.1, "at_least": false, "measured": true, "pass": true}]})");
  scenario::SuiteResult missing;
  missing.entry.id = "crashed";
  missing.exit_code = 139;
  const std::string table = scenario::ResultsTable({r, missing});
  EXPECT_NE(table.find("| `door` | 3.1 | door_angle_error | 0.02 | <= 0.1 | yes | fast |"), std::string::npos) << table;
  EXPECT_NE(table.find("(no result, exit 139)"), std::string::npos) << table;
  const std::string file = ::testing::TempDir() + "/readme.md";
  std::ofstream(file) << "# title\n<!-- scenario-suite:begin -->\nSTALE ROWS\n<!-- scenario-suite:end -->\ntail\n";
  scenario::ReplaceMarkedBlock(file, table);
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str().find("STALE ROWS"), std::string::npos);
  EXPECT_NE(text.str().find("| `door` |"), std::string::npos);
  EXPECT_NE(text.str().find("tail"), std::string::npos);
  std::ofstream(file) << "no markers\n";
  EXPECT_THROW(scenario::ReplaceMarkedBlock(file, table), std::runtime_error);
}

// Ball throw (3.4.2) on the full stack: the world holds the ball at its attached_to frame (no position: it starts
// there), the criteria measure the landing and the release on the simulator's truth, the ball's state comes from
// the simulator (the open-loop estimator estimates doors only: asking for it is an error naming the key).
TEST(Stack, BallThrowHoldsTheBallInTheSimulatedGripper) {
  const planner::Scenario s = scenario::LoadFullStackScenario("ball_throw", {"objects.ball.mass=0.3"}, nullptr);
  const model::Model model = model::Model::FromUrdfFile(s.planner.urdf_path, model::ModelOptions::AlmaC());
  const auto settings = scenario::ReadStackSettings(s);
  EXPECT_TRUE(settings.ground_truth_estimator);
  const YAML::Node w = scenario::MakeWorld(s, scenario::ResolvedConfig(s, model), settings);
  ASSERT_EQ(w["objects"].size(), 1u);
  const YAML::Node b = w["objects"][0];
  EXPECT_EQ(b["kind"].as<std::string>(), "ball");
  EXPECT_EQ(b["name"].as<std::string>(), "ball");
  EXPECT_EQ(b["attached_to"].as<std::string>(), "ARM_EE");
  EXPECT_FALSE(b["position"]) << "a held ball starts at its frame";
  EXPECT_DOUBLE_EQ(b["mass"].as<double>(), 0.3);
  // The full stack prices the arm joint accelerations: the WBC expects the plan's state with the 6 previous arm
  // joint velocities; the door push does not.
  const auto wbc_params = [](const YAML::Node& launch) {
    for (const auto& p : launch["processes"])
      for (const auto& c : p["components"])
        if (c["name"].as<std::string>() == "wbc") return c["params"];
    return YAML::Node();
  };
  EXPECT_GT(s.planner.weights.arm_joint_acceleration, 0.0);
  EXPECT_EQ(wbc_params(scenario::MakeLaunch(s, {}, "/tmp/world.yaml", settings))["previous_arm_velocities"].as<int>(), 6);
  const planner::Scenario door = scenario::LoadFullStackScenario("door_push_arm", {}, nullptr);
  EXPECT_EQ(wbc_params(scenario::MakeLaunch(door, {}, "/tmp/world.yaml", scenario::ReadStackSettings(door)))
                ["previous_arm_velocities"].as<int>(0), 0);  // absent: the WBC's default 0
  bool landing = false, release = false;
  for (const auto& c : settings.criteria) {
    landing = landing || (c.metric == "landing_error" && c.object == "ball" && !c.at_least);
    release = release || (c.metric == "release_time" && c.object == "ball" && c.at_least);
  }
  EXPECT_TRUE(landing);
  EXPECT_TRUE(release);
  const auto& metrics = scenario::FullStackMetrics();
  EXPECT_NE(std::find(metrics.begin(), metrics.end(), "landing_error"), metrics.end());
  EXPECT_NE(std::find(metrics.begin(), metrics.end(), "release_time"), metrics.end());
  try {
    scenario::ReadStackSettings(planner::LoadScenario("ball_throw", {"run.sim.estimator=open_loop"}));
    FAIL() << "open-loop estimator with a ball";
  } catch (const planner::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("run.sim.estimator"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("ground_truth"), std::string::npos) << e.what();
  }
  // The baseline: the same stack with a prescribed switch; its criterion states the thesis' miss (at least 0.15 m).
  const auto base = scenario::ReadStackSettings(
      scenario::LoadFullStackScenario("ball_throw_multi_phase", {"planner.switch_time=0.7"}, nullptr));
  bool miss = false;
  for (const auto& c : base.criteria) miss = miss || (c.metric == "landing_error" && c.at_least);
  EXPECT_TRUE(miss);
}
