// The planner component over DDS: RobotState (+ ObjectState) in, MpcPlan out, with the problem's dimensions and a
// first state equal to the measurement.
#include "alma/model/model.hpp"
#include "alma/planner/plan_runner.hpp"
#include "alma/planner/planner_component.hpp"
#include "alma/runtime/host.hpp"
#include "alma/runtime/registry.hpp"
#include "alma/runtime/testing.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <thread>

ALMA_REGISTER_COMPONENT(alma::planner::PlannerComponent, "planner", "contact-implicit MPC (test registration)");

namespace alma::planner {
namespace {

using namespace alma::runtime;

/// The door-push scenario's robot with its standing defaults, and a RobotState measuring it.
PlannerConfig StandingConfig() {
  const Scenario s = LoadScenario("door_push_arm");
  const auto model = model::Model::FromUrdfFile(s.planner.urdf_path, model::ModelOptions::AlmaC());
  return ResolveRobotDefaults(model, s.planner);
}
msg::RobotState StandingRobotState(const PlannerConfig& c) {
  msg::RobotState rs{};
  rs.base_position()[2] = c.base_position.z();
  rs.base_orientation()[3] = 1.0;
  for (int i = 0; i < 18; ++i) rs.q()[i] = c.nominal_joints[i];
  rs.valid(true);
  return rs;
}

TEST(PlannerComponent, PublishesPlansFromRobotState) {
  testkit::ShmGuard shm;
  Participant test_side("test", testkit::IsolatedTransport());
  Publisher<msg::RobotState> state_pub(test_side, "/alma/robot_state", QosProfile::kState);
  Subscription<msg::MpcPlan> plan_sub(test_side, "/alma/mpc_plan", QosProfile::kPlan);
  Participant host_side("host", testkit::IsolatedTransport());
  ComponentHost host(host_side);
  host.Add({"planner", "planner", YAML::Load("scenario: door_push_arm\nset: [objects.door.stiffness=5]"), "<test>", ""});
  host.Start();

  // The measured robot: standing at the scenario's nominal pose.
  const PlannerConfig c = StandingConfig();
  const msg::RobotState rs = StandingRobotState(c);
  ASSERT_TRUE(testkit::WaitUntil([&] { return state_pub.MatchedSubscriptions() > 0; }));
  // Wait for three plans and one whose update was accepted: an update the MPC rejects (a cost jump, at most a few
  // in a row by design, mpc.cpp) republishes the last good plan with a negative solver_status.
  msg::MpcPlan plan;
  ASSERT_TRUE(testkit::WaitUntil([&] {
    state_pub.Publish(rs);
    return plan_sub.Count() >= 3 && plan_sub.Latest(plan) && plan.solver_status() >= 0;
  }, std::chrono::seconds(60)));
  EXPECT_EQ(plan.nx(), 32u);
  EXPECT_EQ(plan.nu(), 35u);
  EXPECT_EQ(plan.nodes(), 61u);  // N + 1 states for T = 1 s at dt = 1/60
  ASSERT_EQ(plan.x().size(), static_cast<size_t>(plan.nodes() * plan.nx()));
  EXPECT_NEAR(plan.x()[8], c.base_position.z(), 1e-9);  // x_0 = measurement: base height
  EXPECT_NEAR(plan.x()[12 + 1], c.nominal_joints[1], 1e-9);
  EXPECT_EQ(plan.foot_contact()[0], 0x0f);  // stance: all four feet
  EXPECT_GE(plan.solver_status(), 0);
  EXPECT_TRUE(plan.has_gains());
  host.RequestStop();
  host.Join();
  EXPECT_FALSE(host.AnyFailed());
}

TEST(PlannerComponent, FollowsSimulationTime) {
  testkit::ShmGuard shm;
  Participant test_side("test", testkit::IsolatedTransport());
  Publisher<msg::RobotState> state_pub(test_side, "/alma/robot_state", QosProfile::kState);
  Publisher<msg::SimClock> clock_pub(test_side, "/alma/sim/clock", QosProfile::kStatus);
  Subscription<msg::MpcPlan> plan_sub(test_side, "/alma/mpc_plan", QosProfile::kPlan);
  Participant host_side("host", testkit::IsolatedTransport());
  ComponentHost host(host_side);
  host.Add({"planner", "planner", YAML::Load("scenario: door_push_arm\nuse_sim_time: true"), "<test>", ""});
  host.Start();
  const PlannerConfig c = StandingConfig();
  const msg::RobotState rs = StandingRobotState(c);
  ASSERT_TRUE(testkit::WaitUntil([&] { return state_pub.MatchedSubscriptions() > 0 && clock_pub.MatchedSubscriptions() > 0; }));
  // No clock yet: no plan, even with a valid robot state.
  for (int i = 0; i < 20; ++i) {
    state_pub.Publish(rs);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(plan_sub.Count(), 0u);
  msg::SimClock clock{};
  clock.sim_time_ns(7'000'000'000ull);  // the simulator is at 7 s
  ASSERT_TRUE(testkit::WaitUntil([&] {
    clock_pub.Publish(clock);
    state_pub.Publish(rs);
    return plan_sub.Count() >= 1;
  }, std::chrono::seconds(60)));
  msg::MpcPlan plan;
  ASSERT_TRUE(plan_sub.Latest(plan));
  EXPECT_NEAR(static_cast<double>(plan.t0_ns()), 7e9, 1.0);  // stamped in simulation time
  host.RequestStop();
  host.Join();
  EXPECT_FALSE(host.AnyFailed());
}

// PlanReleasesObject: released when no contact point's planned force on the object exceeds the threshold at any
// node; a force at the last node, an invalid plan or an unknown object is no release.
TEST(PlannerComponent, PlanReleasesAnObjectOnlyWithoutForceOnItInTheWholeHorizon) {
  const Scenario s = LoadScenario("ball_throw");
  auto model = std::make_shared<const model::Model>(model::Model::FromUrdfFile(s.planner.urdf_path, model::ModelOptions::AlmaC()));
  const ContactImplicitProblem problem(model, ResolveRobotDefaults(*model, s.planner));
  const Layout& l = problem.layout();
  Plan plan;
  plan.valid = true;
  plan.u.assign(10, Eigen::VectorXd::Zero(l.nu()));
  EXPECT_TRUE(PlanReleasesObject(plan, l, 0));
  const int f = l.ManipulationForce(l.Pair(0, 0));
  plan.u[9][f + 2] = -0.8;  // below 1 N
  EXPECT_TRUE(PlanReleasesObject(plan, l, 0));
  plan.u[9][f + 2] = -4.9;  // held at the end of the horizon
  EXPECT_FALSE(PlanReleasesObject(plan, l, 0));
  EXPECT_TRUE(PlanReleasesObject(plan, l, 0, 5.0));
  EXPECT_FALSE(PlanReleasesObject(plan, l, 1));
  EXPECT_FALSE(PlanReleasesObject(plan, l, -1));
  plan.u[9][f + 2] = 0.0;
  plan.valid = false;
  EXPECT_FALSE(PlanReleasesObject(plan, l, 0));
}

// The grasp release of a held ball (docs/scenarios.md, "Ball throw"): in the multi-phase baseline with the switch at
// 0.1 s the plan puts no force on the ball from the first update at t >= 0.1 s on, and the planner publishes the
// release (name, frame, state RELEASED) then, not before; the CIO plan of the same throw holds the ball at t = 0.
TEST(PlannerComponent, PublishesTheReleaseOfAHeldBallWhenThePlanLetsGo) {
  testkit::ShmGuard shm;
  Participant test_side("test", testkit::IsolatedTransport());
  Publisher<msg::RobotState> state_pub(test_side, "/alma/robot_state", QosProfile::kState);
  Publisher<msg::SimClock> clock_pub(test_side, "/alma/sim/clock", QosProfile::kStatus);
  Subscription<msg::MpcPlan> plan_sub(test_side, "/alma/mpc_plan", QosProfile::kPlan);
  Subscription<msg::Grasp> grasp_sub(test_side, "/alma/grasp_command", QosProfile::kStatus);
  Participant host_side("host", testkit::IsolatedTransport());
  ComponentHost host(host_side);
  host.Add({"planner", "planner",
            YAML::Load("scenario: ball_throw_multi_phase\nset: [planner.switch_time=0.1]\nuse_sim_time: true"),
            "<test>", ""});
  host.Start();
  const Scenario s = LoadScenario("ball_throw");
  const auto model = model::Model::FromUrdfFile(s.planner.urdf_path, model::ModelOptions::AlmaC());
  const msg::RobotState rs = StandingRobotState(ResolveRobotDefaults(model, s.planner));
  ASSERT_TRUE(testkit::WaitUntil([&] { return state_pub.MatchedSubscriptions() > 0 && clock_pub.MatchedSubscriptions() > 0; }));
  msg::SimClock clock{};
  double released_at = -1.0, last_plan_t0 = -1.0;
  msg::Grasp g{};
  for (int k = 0; k <= 12 && released_at < 0.0; ++k) {  // simulation time k / 60 s, one plan per tick
    clock.sim_time_ns(static_cast<uint64_t>(std::llround(k * 1e9 / 60.0)));
    const size_t plans = plan_sub.Count();
    ASSERT_TRUE(testkit::WaitUntil([&] {
      clock_pub.Publish(clock);
      state_pub.Publish(rs);
      msg::MpcPlan p;
      return plan_sub.Count() > plans && plan_sub.Latest(p) &&
             std::llabs(static_cast<long long>(p.t0_ns()) - static_cast<long long>(clock.sim_time_ns())) < 1000;
    }, std::chrono::seconds(60))) << "no plan at t = " << k / 60.0;
    last_plan_t0 = k / 60.0;
    if (grasp_sub.Latest(g)) released_at = g.header().stamp_ns() * 1e-9;
  }
  ASSERT_GE(released_at, 0.0) << "no release by t = " << last_plan_t0;
  EXPECT_NEAR(released_at, 0.1, 1e-6) << "the baseline's release is its switch time";
  EXPECT_EQ(g.state(), msg::GRASP_RELEASED);
  EXPECT_STREQ(g.name().data(), "ball");
  EXPECT_STREQ(g.frame().data(), "ARM_EE");
  EXPECT_EQ(g.object_id(), 0u);
  host.RequestStop();
  host.Join();
  EXPECT_FALSE(host.AnyFailed());
}

// A failed update (here: a non-finite measurement) keeps the last good plan, reports the failure in the plan's
// solver_status and on ComponentStatus, and the next good measurement clears it.
TEST(PlannerComponent, FailedUpdateKeepsTheLastPlanAndIsReported) {
  testkit::ShmGuard shm;
  Participant test_side("test", testkit::IsolatedTransport());
  Publisher<msg::RobotState> state_pub(test_side, "/alma/robot_state", QosProfile::kState);
  Subscription<msg::MpcPlan> plan_sub(test_side, "/alma/mpc_plan", QosProfile::kPlan);
  std::mutex status_mutex;
  msg::ComponentStatus status{};
  Subscription<msg::ComponentStatus> status_sub(test_side, kComponentStatusTopic, QosProfile::kStatus,
                                                [&](const msg::ComponentStatus& st) {
                                                  if (std::string(st.name()) != "planner") return;
                                                  std::lock_guard<std::mutex> lock(status_mutex);
                                                  status = st;
                                                });
  Participant host_side("host", testkit::IsolatedTransport());
  ComponentHost host(host_side);
  host.Add({"planner", "planner", YAML::Load("scenario: door_push_arm"), "<test>", ""});
  host.Start();
  const PlannerConfig c = StandingConfig();
  const msg::RobotState good = StandingRobotState(c);
  ASSERT_TRUE(testkit::WaitUntil([&] { return state_pub.MatchedSubscriptions() > 0; }));
  ASSERT_TRUE(testkit::WaitUntil([&] {
    state_pub.Publish(good);
    return plan_sub.Count() >= 2;
  }, std::chrono::seconds(60)));
  msg::MpcPlan last_good;
  ASSERT_TRUE(plan_sub.Latest(last_good));
  msg::RobotState bad = good;
  bad.q()[3] = std::numeric_limits<double>::quiet_NaN();
  msg::MpcPlan plan;
  ASSERT_TRUE(testkit::WaitUntil([&] {
    state_pub.Publish(bad);
    return plan_sub.Latest(plan) && plan.solver_status() < 0;
  }, testkit::kGenerousTimeout)) << "no failed update reported in MpcPlan.solver_status";
  for (size_t i = 0; i < plan.x().size(); ++i) EXPECT_TRUE(std::isfinite(plan.x()[i])) << i;
  EXPECT_LE(plan.t0_ns(), last_good.t0_ns() + 20'000'000ull);  // still a plan from before the bad state
  ASSERT_TRUE(testkit::WaitUntil([&] {
    state_pub.Publish(bad);
    std::lock_guard<std::mutex> lock(status_mutex);
    return status.error_code() >= 800 && status.error_code() < 900;
  }, testkit::kGenerousTimeout)) << "no planner fault on ComponentStatus";
  {
    std::lock_guard<std::mutex> lock(status_mutex);
    EXPECT_EQ(status.state(), msg::LIFECYCLE_ACTIVE);
    EXPECT_FALSE(std::string(status.last_error()).empty());
  }
  ASSERT_TRUE(testkit::WaitUntil([&] {
    state_pub.Publish(good);
    std::lock_guard<std::mutex> lock(status_mutex);
    return status.error_code() == 0;
  }, testkit::kGenerousTimeout)) << "the fault was not cleared by a good update";
  host.RequestStop();
  host.Join();
  EXPECT_FALSE(host.AnyFailed());
}

TEST(PlannerComponent, BadScenarioFailsConfigure) {
  Participant p("host", testkit::IsolatedTransport());
  ComponentHost host(p);
  Component& planner = host.Add({"planner", "planner", YAML::Load("scenario: no_such_scenario"), "<test>", ""});
  EXPECT_FALSE(planner.Configure(YAML::Load("scenario: no_such_scenario"), "<test>"));
}

}  // namespace
}  // namespace alma::planner
