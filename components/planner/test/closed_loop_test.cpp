// Closed-loop MPC runs in the planner's own model (issue acceptance: door push with the arm end-effector for
// stiffness 0 and 5 N m/rad). Each asserts the scenario's own success criteria.
#include "alma/planner/plan_runner.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>

namespace alma::planner {
namespace {

void ExpectScenarioSucceeds(const std::string& name, std::vector<std::string> overrides = {}) {
  // ALMA_TEST_SETS="k=v k=v": extra overrides, for exploring settings from the shell.
  if (const char* extra = std::getenv("ALMA_TEST_SETS")) {
    std::istringstream in(extra);
    for (std::string kv; in >> kv;) overrides.push_back(kv);
  }
  const Scenario s = LoadScenario(name, overrides);
  const PlanRunResult r = RunPlan(s, std::getenv("ALMA_TEST_VERBOSE") != nullptr);
  for (const auto& c : r.criteria)
    EXPECT_TRUE(c.pass) << name << ": " << c.name << " = " << c.value << (c.at_least ? " (need >= " : " (need <= ")
                        << c.threshold << ")";
  for (const auto& o : r.objects)
    std::cout << name << ": object " << o.id << " final " << o.final_position.transpose() << " target "
              << o.target.transpose() << "\n";
  if (const char* out = std::getenv("ALMA_TEST_OUT")) WritePlanOutputs(r, std::string(out) + "/" + s.name);
  EXPECT_TRUE(r.success);
  EXPECT_EQ(r.mpc_failures, 0);
}

TEST(PlannerClosedLoop, DoorPushArmStiffness0) { ExpectScenarioSucceeds("door_push_arm", {"objects.door.stiffness=0"}); }
// Values the scenario file does not name: the planner must solve the task, not a tuned instance of it.
TEST(PlannerClosedLoop, DoorPushHeavierStifferDoorOtherTarget) {
  ExpectScenarioSucceeds("door_push_arm", {"objects.door.stiffness=8", "objects.door.mass=12", "objects.door.target=[0.4]"});
}
TEST(PlannerClosedLoop, DoorPushYawedBaseOtherTarget) {
  ExpectScenarioSucceeds("door_push_arm",
                         {"objects.door.stiffness=3", "objects.door.target=[0.6]", "robot.base_euler_zyx=[0.15,0,0]"});
}
TEST(PlannerClosedLoop, DoorPushArmStiffness5) { ExpectScenarioSucceeds("door_push_arm", {"objects.door.stiffness=5"}); }
// Arm end-effector, elbow and LF foot on one door (thesis 3.2; `alma bench mpc` case (b)).
TEST(PlannerClosedLoop, DoorPushThreeContacts) { ExpectScenarioSucceeds("door_push_three_contacts"); }

// Two doors, arm end-effector and left-front foot in paw-up (thesis 3.3): both within 0.05 rad of their targets.
TEST(PlannerClosedLoop, TwoDoorsArmAndFoot) { ExpectScenarioSucceeds("two_doors_arm_foot"); }
TEST(PlannerClosedLoop, TwoDoorsOtherTargetsAndStiffness) {
  ExpectScenarioSucceeds("two_doors_arm_foot", {"objects.door1.target=[0.35]", "objects.door2.stiffness=4"});
}

// Trot in place with the MPC updated on a 1 ms clock (as in lockstep) while a gait phase boundary lies just after
// a node (lead-in 17 ms vs dt = 1/60 s): the node grid must stay fixed between updates. When it followed the
// jittering update time, the boundary node's stance flipped under its warm start, it became a flight node (all
// ground forces at the friction-cone floor) and the plan diverged within 1.5 s (the robot fell through z = 0).
TEST(PlannerClosedLoop, TrotKeepsItsNodeGridUnderUpdateJitter) {
  const Scenario s = LoadScenario("trot_in_place", {"planner.gait_lead_in=0.017", "run.duration=3"});
  const PlanRunResult r = RunPlan(s, false);
  EXPECT_LT(r.diverged_at, 0.0);
  EXPECT_EQ(r.mpc_failures, 0);
  std::vector<int> fz;
  for (const char* foot : {"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"}) {
    const auto it = std::find(r.input_names.begin(), r.input_names.end(), std::string("fg_") + foot + "_z");
    ASSERT_NE(it, r.input_names.end()) << foot;
    fz.push_back(static_cast<int>(it - r.input_names.begin()));
  }
  ASSERT_FALSE(r.samples.empty());
  const double z0 = r.samples.front().x[Layout::kBasePosition + 2];
  double min_support = 1e9, max_height_error = 0.0;
  for (const auto& sample : r.samples) {
    double support = 0.0;
    for (int i : fz) support += sample.u[i];
    min_support = std::min(min_support, support);
    max_height_error = std::max(max_height_error, std::abs(sample.x[Layout::kBasePosition + 2] - z0));
  }
  EXPECT_GT(min_support, 300.0) << "a trot has no flight phase (weight 557 N)";
  EXPECT_LT(max_height_error, 0.03);
}

// Ball throw (thesis 3.4.2): the contact-implicit planner chooses the release itself (> 0), the ball lands within
// 0.1 m of the target, and no force acts on it from more than 1 cm (all three criteria of the scenario).
void ExpectBallThrow(std::vector<std::string> overrides) {
  if (const char* extra = std::getenv("ALMA_TEST_SETS")) {  // as in ExpectScenarioSucceeds
    std::istringstream in(extra);
    for (std::string kv; in >> kv;) overrides.push_back(kv);
  }
  const Scenario s = LoadScenario("ball_throw", overrides);
  const PlanRunResult r = RunPlan(s, std::getenv("ALMA_TEST_VERBOSE") != nullptr);
  EXPECT_LT(r.diverged_at, 0.0);
  for (const auto& c : r.criteria)
    EXPECT_TRUE(c.pass) << "ball_throw: " << c.name << " = " << c.value << " (threshold " << c.threshold << ")";
  EXPECT_EQ(r.criteria.size(), 3u);
  // The throw is over: the hand let go before the ball touched down, and the landed ball rests near the target
  // (the ball model has ground friction), i.e. nothing blew up after the landing.
  const auto name = std::find(r.state_names.begin(), r.state_names.end(), "ball_q0");
  ASSERT_NE(name, r.state_names.end());
  const int iq = static_cast<int>(name - r.state_names.begin());
  double touchdown = -1.0;
  for (size_t i = 1; i < r.samples.size() && touchdown < 0; ++i)
    if (r.samples[i - 1].x[iq + 2] > 0.05 && r.samples[i].x[iq + 2] <= 0.05) touchdown = r.samples[i].t;
  ASSERT_GT(touchdown, 0.0) << "the ball never landed";
  for (const auto& c : r.criteria) {
    if (c.name == "release_time_s") {
      EXPECT_LT(c.value, touchdown) << "force on the ball after it landed";
    }
  }
  ASSERT_FALSE(r.objects.empty());
  const Eigen::Vector2d rest = r.objects[0].final_position.head<2>(), target = r.objects[0].target.head<2>();
  EXPECT_LT((rest - target).norm(), 0.15) << "ball at rest at " << rest.transpose();
  if (const char* out = std::getenv("ALMA_TEST_OUT")) WritePlanOutputs(r, std::string(out) + "/" + s.name);
}
TEST(PlannerClosedLoop, BallThrowLandsOnTarget) { ExpectBallThrow({}); }
TEST(PlannerClosedLoop, BallThrowOtherTarget) { ExpectBallThrow({"objects.ball.target=[1.6,0.2,0.05]"}); }

}  // namespace
}  // namespace alma::planner
