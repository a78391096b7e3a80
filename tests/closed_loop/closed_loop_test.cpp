// Issue 6, item 5: closed-loop runs in Bullet through DDS in lockstep. Each case runs `alma scenario run` (the
// components composed in one process, an isolated DDS domain) and asserts the acceptance on its metrics.json:
// stand still and trot in place 10 s (base within 5 cm of its reference, no foot slipping more than 2 cm), walk 1 m
// (within 10 cm of the goal), door push with the arm end-effector for stiffness 0 and 5 N m/rad to 0.5 and 1.5 rad
// (true angle within 0.1 rad, open-loop estimate within 15 %, thesis figs. 3.2 and 3.13); and issue 8: the door
// pushes again with `backend: can` (joint driver -> user-space CAN -> actuator emulator -> Bullet).
#include "alma/runtime/testing.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

namespace tk = alma::runtime::testkit;

namespace {

nlohmann::json RunScenario(const std::string& name, const std::vector<std::string>& sets, const std::string& tag,
                           bool bag = false) {
  tk::IsolatedDomainId();
  const std::string out = std::string(ALMA_BINARY_DIR) + "/closed_loop/" + tag;
  std::filesystem::remove_all(out);
  std::vector<std::string> argv{tk::AlmaExecutable(), "scenario", "run", name, "--out", out, "--quiet", "--no-plots"};
  if (!bag) argv.push_back("--no-bag");
  for (const auto& s : sets) {
    argv.push_back("--set");
    argv.push_back(s);
  }
  std::string output;
  const int rc = tk::RunCommand(argv, &output, std::chrono::minutes(30));
  std::printf("%s\n", output.c_str());
  EXPECT_TRUE(rc == 0 || rc == 1) << "alma scenario run failed to run (exit " << rc << ")";
  std::ifstream in(out + "/metrics.json");
  EXPECT_TRUE(in.good()) << "no metrics.json in " << out;
  nlohmann::json m;
  if (in.good()) in >> m;
  return m;
}

double Criterion(const nlohmann::json& m, const std::string& metric) {
  for (const auto& c : m["criteria"])
    if (c.value("metric", "") == metric && c["value"].is_number()) return c["value"].get<double>();
  ADD_FAILURE() << "no measured criterion " << metric;
  return std::numeric_limits<double>::quiet_NaN();
}

void ExpectDoor(double stiffness, double target, bool can = false) {
  char tag[64];
  std::snprintf(tag, sizeof tag, "door_k%g_t%g%s", stiffness, target, can ? "_can" : "");
  std::vector<std::string> sets{"objects.door.stiffness=" + std::to_string(stiffness),
                                "objects.door.target=[" + std::to_string(target) + "]"};
  if (can) sets.push_back("run.sim.backend=can");
  const bool bag = stiffness == 0 && target < 1 && !can;  // one run also records its MCAP file (issue 9)
  const auto m = RunScenario("door_push_arm", sets, tag, bag);
  ASSERT_TRUE(m.contains("objects"));
  if (bag) {
    ASSERT_TRUE(m.contains("bag")) << m.dump(2);
    EXPECT_EQ(m["bag"]["error"].get<std::string>(), "");
    EXPECT_GT(m["bag"]["messages"].get<uint64_t>(), 7000u) << "every topic of 7 s at 1 kHz";
    EXPECT_GT(std::filesystem::file_size(std::string(ALMA_BINARY_DIR) + "/closed_loop/" + tag + "/run.mcap"), 0u);
  }
  const double final_angle = m["objects"][0]["final"][0].get<double>();
  EXPECT_NEAR(final_angle, target, 0.1) << "true door angle";
  EXPECT_LT(m["objects"][0]["estimate_error_max_rel"].get<double>(), 0.15) << "open-loop estimate vs truth";
  EXPECT_TRUE(m["success"].get<bool>()) << m.dump(2);
}

}  // namespace

TEST(ClosedLoop, StandStill10s) {
  const auto m = RunScenario("stand_still", {}, "stand_still");
  EXPECT_LT(Criterion(m, "base_position_error_max"), 0.05);
  EXPECT_LT(Criterion(m, "foot_slip_max"), 0.02);
  EXPECT_TRUE(m.value("success", false)) << m.dump(2);
}

TEST(ClosedLoop, TrotInPlace10s) {
  const auto m = RunScenario("trot_in_place", {}, "trot_in_place");
  EXPECT_LT(Criterion(m, "base_position_error_max"), 0.05);
  EXPECT_LT(Criterion(m, "foot_slip_max"), 0.02);
  EXPECT_TRUE(m.value("success", false)) << m.dump(2);
}

TEST(ClosedLoop, WalkForward1m) {
  const auto m = RunScenario("walk_forward", {}, "walk_forward");
  EXPECT_LT(Criterion(m, "goal_distance"), 0.1);
  EXPECT_TRUE(m.value("success", false)) << m.dump(2);
}

TEST(ClosedLoop, DoorPushStiffness0To0p5) { ExpectDoor(0.0, 0.5); }
TEST(ClosedLoop, DoorPushStiffness0To1p5) { ExpectDoor(0.0, 1.5); }
TEST(ClosedLoop, DoorPushStiffness5To0p5) { ExpectDoor(5.0, 0.5); }
TEST(ClosedLoop, DoorPushStiffness5To1p5) { ExpectDoor(5.0, 1.5); }

// Issue 8: the same door pushes with the joint driver on CAN (user-space buses, emulated actuators in the loop).
TEST(ClosedLoop, DoorPushCanStiffness0To0p5) { ExpectDoor(0.0, 0.5, true); }
TEST(ClosedLoop, DoorPushCanStiffness0To1p5) { ExpectDoor(0.0, 1.5, true); }
TEST(ClosedLoop, DoorPushCanStiffness5To0p5) { ExpectDoor(5.0, 0.5, true); }
TEST(ClosedLoop, DoorPushCanStiffness5To1p5) { ExpectDoor(5.0, 1.5, true); }
