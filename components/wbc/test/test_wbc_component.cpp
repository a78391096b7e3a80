// The WBC component over DDS: a standing RobotState and a standing MpcPlan (four feet in stance, weight on the
// feet) give an active JointCommand with finite, gravity-compensating knee torques; before the first active command
// the start-up hold holds the measured joints; a NaN plan, a stale plan, a RobotState the WBC rejects (joint beyond
// its limit) and an invalid RobotState give the damping command with a reported fault; Step() allocates nothing; bad parameters fail configure.
#include "alma/model/algorithms.hpp"
#include "alma/planner/layout.hpp"
#include "alma/runtime/host.hpp"
#include "alma/runtime/registry.hpp"
#include "alma/runtime/testing.hpp"
#include "alma/wbc/wbc_component.hpp"
#include "alma/testing/allocation_counter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <mutex>
#include <thread>

ALMA_REGISTER_COMPONENT(alma::wbc::WbcComponent, "wbc", "whole-body controller (test registration)");
#ifdef ALMA_WBC_TEST_WITH_PLANNER
#include "alma/planner/plan_runner.hpp"
#include "alma/planner/planner_component.hpp"
ALMA_REGISTER_COMPONENT(alma::planner::PlannerComponent, "planner", "contact-implicit MPC (test registration)");
#endif

namespace alma::wbc {
namespace {

using namespace alma::runtime;
using planner::Layout;

const model::Model& AlmaC() {
  static const model::Model m =
      model::Model::FromUrdfFile(std::string(ALMA_SOURCE_DIR) + "/config/robot/alma_c.urdf", model::ModelOptions::AlmaC());
  return m;
}

const char* const kFeet[4] = {"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"};

// Bent legs, arm folded, base raised so that the lowest foot touches z = 0 (as in test_whole_body_controller).
Eigen::VectorXd StandingQ() {
  const model::Model& m = AlmaC();
  Eigen::VectorXd q = m.Neutral();
  const auto set = [&](const char* name, double value) { q(7 + m.JointIndex(name)) = value; };
  set("LF_HFE", 0.6), set("LF_KFE", -1.2), set("RF_HFE", 0.6), set("RF_KFE", -1.2);
  set("LH_HFE", -0.6), set("LH_KFE", 1.2), set("RH_HFE", -0.6), set("RH_KFE", 1.2);
  set("ARM_SH_FLE", 0.5), set("ARM_EL_FLE", -1.0);
  model::Data<double> d(m);
  model::ForwardKinematics(m, d, q);
  double zmin = 1e9;
  for (const char* foot : kFeet) zmin = std::min(zmin, d.frame_position[m.FrameIndex(foot)].z());
  q(2) -= zmin;
  return q;
}

msg::RobotState StandingState(const Eigen::VectorXd& q) {
  msg::RobotState rs{};
  for (int i = 0; i < 3; ++i) rs.base_position()[i] = q(i);
  for (int i = 0; i < 4; ++i) rs.base_orientation()[i] = q(3 + i);
  for (int j = 0; j < 18; ++j) rs.q()[j] = q(7 + j);
  rs.valid(true);
  return rs;
}

// Standing plan of the door_push_arm layout (one ARM_EE point, a 1-DoF door): 61 nodes at 1/60 s, every node the
// standing pose, f_g = m g / 4 on each foot, zero joint velocities, all feet in stance, no manipulation.
msg::MpcPlan StandingPlan(const Eigen::VectorXd& q, uint64_t t0_ns) {
  const Layout l(18, 4, 1, {1});
  const int nodes = 61, nx = l.nx(), nu = l.nu();
  msg::MpcPlan p{};
  p.t0_ns(t0_ns);
  p.dt(1.0 / 60.0);
  p.nodes(nodes);
  p.nx(nx);
  p.nu(nu);
  p.x().assign(static_cast<size_t>(nodes) * nx, 0.0);
  p.u().assign(static_cast<size_t>(nodes) * nu, 0.0);
  p.foot_contact().assign(nodes, 0x0f);
  p.manip_contact().assign(nodes, 0);
  for (int k = 0; k < nodes; ++k) {
    double* x = p.x().data() + static_cast<size_t>(k) * nx;
    double* u = p.u().data() + static_cast<size_t>(k) * nu;
    for (int i = 0; i < 3; ++i) x[Layout::kBasePosition + i] = q(i);  // identity orientation: Euler angles 0
    for (int j = 0; j < 18; ++j) x[Layout::kJoints + j] = q(7 + j);
    for (int f = 0; f < 4; ++f) u[l.GaitForce(f) + 2] = AlmaC().total_mass() * 9.81 / 4.0;
  }
  p.has_gains(false);
  return p;
}

// Joint torques of a static stance with the weight spread evenly on the feet: tau = g_j(q) - sum J_c,j' f_c.
Eigen::VectorXd StaticTorques(const Eigen::VectorXd& q) {
  const model::Model& m = AlmaC();
  model::Data<double> d(m);
  Eigen::VectorXd tau = model::Gravity(m, d, q);
  model::ForwardKinematics(m, d, q);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, m.nv());
  for (const char* foot : kFeet) {
    model::FrameJacobian(m, d, m.FrameIndex(foot), J);
    tau -= J.topRows<3>().transpose() * Eigen::Vector3d(0, 0, m.total_mass() * 9.81 / 4.0);
  }
  return tau.tail(m.nj());
}

YAML::Node Params() {
  return YAML::Load("rate_hz: 400\nmanipulation_frames: [ARM_EE]\nobject_dofs: [1]\nplan_timeout_s: 0.5\n"
                    "state_timeout_s: 1.0\ndamping_kd: 4.0");
}

bool AllMode(const msg::JointCommand& c, uint8_t mode) {
  for (int j = 0; j < 18; ++j)
    if (c.mode()[j] != mode) return false;
  return true;
}

struct Rig {
  testkit::ShmGuard shm;
  Participant test_side{"test", testkit::IsolatedTransport()};
  std::unique_ptr<Publisher<msg::RobotState>> state_pub =
      std::make_unique<Publisher<msg::RobotState>>(test_side, "/alma/robot_state", QosProfile::kState);
  std::unique_ptr<Publisher<msg::MpcPlan>> plan_pub =
      std::make_unique<Publisher<msg::MpcPlan>>(test_side, "/alma/mpc_plan", QosProfile::kPlan);
  Subscription<msg::JointCommand> cmd_sub{test_side, "/alma/joint_command", QosProfile::kCommand};
  Participant host_side{"host", testkit::IsolatedTransport()};
  ComponentHost host{host_side};
  WbcComponent* wbc = nullptr;
  msg::JointCommand cmd{};

  explicit Rig(YAML::Node params = Params()) {
    wbc = dynamic_cast<WbcComponent*>(&host.Add({"wbc", "wbc", params, "<test>", ""}));
    host.Start();
  }
  ~Rig() {
    host.RequestStop();
    host.Join();
  }
  /// Publishes (state, plan) until a command arrives for which `done(cmd)` holds. Every 5 s without it the state
  /// and the plan go out on new writers: in CI (about 1 run in 10) one of the component's readers stopped
  /// receiving from the test's writer for good (60 s) while the same writer reached other readers (a Fast DDS
  /// stall between two participants of one process, cause unknown; seen on the plan reader, and on 2026-12-24 on
  /// the state reader: "stale robot state"); a new writer is a new match. What the WBC does with the messages is
  /// unchanged, and the test still fails if the command never comes.
  template <class F>
  bool PublishUntil(const msg::RobotState* state, msg::MpcPlan* plan, bool restamp, F done) {
    const auto start = std::chrono::steady_clock::now();
    auto renewed = start;
    return testkit::WaitUntil([&] {
      if (std::chrono::steady_clock::now() - renewed > std::chrono::seconds(5)) {
        std::fprintf(stderr, "test: no such command for 5 s: state and plan go out on new writers\n");
        if (state) {
          state_pub =
              std::make_unique<Publisher<msg::RobotState>>(test_side, "/alma/robot_state", QosProfile::kState);
          testkit::WaitUntil([&] { return state_pub->MatchedSubscriptions() > 0; }, std::chrono::seconds(5));
        }
        if (plan) {
          plan_pub = std::make_unique<Publisher<msg::MpcPlan>>(test_side, "/alma/mpc_plan", QosProfile::kPlan);
          testkit::WaitUntil([&] { return plan_pub->MatchedSubscriptions() > 0; }, std::chrono::seconds(5));
        }
        renewed = std::chrono::steady_clock::now();
      }
      if (state) state_pub->Publish(*state);
      if (plan) {
        if (restamp) plan->t0_ns(SteadyNowNs());
        plan_pub->Publish(*plan);
      }
      return cmd_sub.Latest(cmd) && done(cmd);
    }, std::chrono::seconds(60), std::chrono::milliseconds(20));
  }
};

TEST(WbcComponent, StandingPlanGivesGravityCompensatingActiveCommand) {
  Rig rig;
  ASSERT_NE(rig.wbc, nullptr);
  const Eigen::VectorXd q = StandingQ();
  const msg::RobotState rs = StandingState(q);
  ASSERT_TRUE(testkit::WaitUntil([&] { return rig.state_pub->MatchedSubscriptions() > 0; }));

  // State but no plan yet: the start-up hold (joint PD on the first measured joints, no feed-forward torque, so
  // the robot does not sag while the stack starts) and the fault "no plan".
  ASSERT_TRUE(rig.PublishUntil(&rs, nullptr, false, [](const msg::JointCommand& c) {
    return AllMode(c, msg::JOINT_MODE_ACTIVE);
  }));
  ASSERT_TRUE(testkit::WaitUntil([&] { return rig.wbc->fault() == WbcFault::kNoPlan; }));
  for (int j = 0; j < 18; ++j) {
    EXPECT_DOUBLE_EQ(rig.cmd.kp()[j], 200.0);
    EXPECT_DOUBLE_EQ(rig.cmd.kd()[j], 4.0);
    EXPECT_EQ(rig.cmd.tau_ff()[j], 0.0);
    EXPECT_NEAR(rig.cmd.q_des()[j], q(7 + j), 1e-12);
  }

  // Standing plan (restamped on the controller's steady clock): active command.
  msg::MpcPlan plan = StandingPlan(q, SteadyNowNs());
  ASSERT_TRUE(rig.PublishUntil(&rs, &plan, true, [](const msg::JointCommand& c) {
    return AllMode(c, msg::JOINT_MODE_ACTIVE) && c.kp()[0] == 0.0;  // the WBC's command (joint_kp 0), not the hold
  })) << "fault: " << ToString(rig.wbc->fault()) << ": " << rig.wbc->fault_detail();
  EXPECT_EQ(rig.wbc->fault(), WbcFault::kNone) << rig.wbc->fault_detail();
  const Eigen::VectorXd tau_static = StaticTorques(q);
  for (int j = 0; j < 18; ++j) {
    EXPECT_TRUE(std::isfinite(rig.cmd.tau_ff()[j])) << j;
    EXPECT_NEAR(rig.cmd.q_des()[j], q(7 + j), 1e-9) << j;
    EXPECT_NEAR(rig.cmd.qd_des()[j], 0.0, 1e-9) << j;
  }
  // Knees hold the weight: same sign as the static estimate, same order of magnitude (the WBC distributes the
  // weight by its own force optimisation, not exactly m g / 4 per foot).
  for (const char* knee : {"LF_KFE", "RF_KFE", "LH_KFE", "RH_KFE"}) {
    const int j = AlmaC().JointIndex(knee);
    const double tau = rig.cmd.tau_ff()[j], ref = tau_static(j);
    std::printf("%s: tau_ff %.2f N m, static estimate %.2f N m\n", knee, tau, ref);
    EXPECT_GT(std::abs(ref), 5.0) << knee << ": the static estimate itself should be substantial";
    EXPECT_GT(tau * ref, 0.0) << knee << ": tau " << tau << " vs static " << ref;
    EXPECT_GT(std::abs(tau), 0.5 * std::abs(ref)) << knee;
    EXPECT_LT(std::abs(tau), 2.0 * std::abs(ref)) << knee;
  }
  EXPECT_GT(rig.wbc->active_cycles(), 0u);
  EXPECT_FALSE(rig.host.AnyFailed());
}

TEST(WbcComponent, NaNPlanStalePlanAndInvalidStateGiveDamping) {
  Rig rig;
  const Eigen::VectorXd q = StandingQ();
  msg::RobotState rs = StandingState(q);
  ASSERT_TRUE(testkit::WaitUntil([&] { return rig.state_pub->MatchedSubscriptions() > 0; }));
  msg::MpcPlan good = StandingPlan(q, SteadyNowNs());
  ASSERT_TRUE(rig.PublishUntil(&rs, &good, true, [](const msg::JointCommand& c) {
    return AllMode(c, msg::JOINT_MODE_ACTIVE) && c.kp()[0] == 0.0;  // the WBC's command, not the start-up hold
  })) << ToString(rig.wbc->fault()) << ": " << rig.wbc->fault_detail();

  // A NaN in the planned state: damping, fault "invalid plan".
  msg::MpcPlan bad = good;
  bad.x()[5 * bad.nx() + Layout::kJoints + 2] = std::numeric_limits<double>::quiet_NaN();
  ASSERT_TRUE(rig.PublishUntil(&rs, &bad, true, [](const msg::JointCommand& c) {
    return AllMode(c, msg::JOINT_MODE_DAMPING);
  }));
  ASSERT_TRUE(testkit::WaitUntil([&] { return rig.wbc->fault() == WbcFault::kInvalidPlan; }))
      << ToString(rig.wbc->fault());
  // Reported on ComponentStatus while the component keeps running (the damping command keeps flowing).
  EXPECT_EQ(rig.wbc->LastErrorCode(), kFaultCodeBase + static_cast<int>(WbcFault::kInvalidPlan));
  EXPECT_FALSE(rig.wbc->LastError().empty());
  EXPECT_EQ(rig.wbc->State(), LifecycleState::kActive);
  for (int j = 0; j < 18; ++j) {
    EXPECT_EQ(rig.cmd.kp()[j], 0.0);
    EXPECT_GT(rig.cmd.kd()[j], 0.0);
    EXPECT_EQ(rig.cmd.tau_ff()[j], 0.0);
  }

  // Back to a good plan: active again.
  ASSERT_TRUE(rig.PublishUntil(&rs, &good, true, [](const msg::JointCommand& c) {
    return AllMode(c, msg::JOINT_MODE_ACTIVE) && c.kp()[0] == 0.0;  // the WBC's command, not the start-up hold
  }));
  // A plan stamped 2 s ago (older than plan_timeout_s and beyond its 1 s horizon): damping, "stale plan".
  msg::MpcPlan old = good;
  old.t0_ns(SteadyNowNs() - 2'000'000'000ull);
  ASSERT_TRUE(rig.PublishUntil(&rs, &old, false, [](const msg::JointCommand& c) {
    return AllMode(c, msg::JOINT_MODE_DAMPING);
  }));
  ASSERT_TRUE(testkit::WaitUntil([&] { return rig.wbc->fault() == WbcFault::kStalePlan; }));

  // A measured joint far beyond its URDF limit: the WBC rejects its input (its own check), damping.
  msg::RobotState beyond = rs;
  beyond.q()[AlmaC().JointIndex("LF_HAA")] = 3.0;
  ASSERT_TRUE(rig.PublishUntil(&beyond, &good, true, [&](const msg::JointCommand& c) {
    return AllMode(c, msg::JOINT_MODE_DAMPING) && rig.wbc->fault() == WbcFault::kWbcRejected;
  })) << ToString(rig.wbc->fault()) << ": " << rig.wbc->fault_detail();

  // An invalid RobotState (estimator not converged) with a good plan: damping, "invalid robot state".
  msg::RobotState invalid = rs;
  invalid.valid(false);
  ASSERT_TRUE(rig.PublishUntil(&invalid, &good, true, [&](const msg::JointCommand& c) {
    return AllMode(c, msg::JOINT_MODE_DAMPING) && rig.wbc->fault() == WbcFault::kInvalidState;
  }));
  EXPECT_FALSE(rig.host.AnyFailed());
}

// The planner dies (no new plan): the WBC keeps tracking the last plan for plan_hold_s after it arrived, then
// stands (joint PD on the joints measured then, start-up hold gains, no feed-forward; fault kPlanLost on
// ComponentStatus); a new plan resumes tracking.
TEST(WbcComponent, LostPlannerHoldsThePlanThenStandsAndANewPlanResumes) {
  YAML::Node params = Params();
  params["plan_hold_s"] = 0.3;
  Rig rig(params);
  const Eigen::VectorXd q = StandingQ();
  const msg::RobotState rs = StandingState(q);
  ASSERT_TRUE(testkit::WaitUntil([&] { return rig.state_pub->MatchedSubscriptions() > 0; }));
  msg::MpcPlan plan = StandingPlan(q, SteadyNowNs());
  auto tracking = [](const msg::JointCommand& c) { return AllMode(c, msg::JOINT_MODE_ACTIVE) && c.kp()[0] == 0.0; };
  ASSERT_TRUE(rig.PublishUntil(&rs, &plan, true, tracking)) << ToString(rig.wbc->fault());
  // The last plan (the planner dies here); the state keeps coming.
  plan.t0_ns(SteadyNowNs());
  rig.plan_pub->Publish(plan);
  const uint64_t last_plan_ns = SteadyNowNs();
  const uint64_t plans = rig.wbc->plans_received();
  bool saw_tracking_after_last_plan = false;
  ASSERT_TRUE(rig.PublishUntil(&rs, nullptr, false, [&](const msg::JointCommand& c) {
    if (tracking(c) && c.header().stamp_ns() > last_plan_ns) saw_tracking_after_last_plan = true;
    return AllMode(c, msg::JOINT_MODE_ACTIVE) && c.kp()[0] == 200.0;
  }));
  const double stood_after_s = 1e-9 * static_cast<double>(SteadyNowNs() - last_plan_ns);
  EXPECT_TRUE(saw_tracking_after_last_plan) << "the last plan is held (tracked) first";
  EXPECT_GE(stood_after_s, 0.3) << "stand only after plan_hold_s";
  EXPECT_EQ(rig.wbc->fault(), WbcFault::kPlanLost) << rig.wbc->fault_detail();
  EXPECT_EQ(rig.wbc->LastErrorCode(), kFaultCodeBase + static_cast<int>(WbcFault::kPlanLost));
  EXPECT_EQ(rig.wbc->State(), LifecycleState::kActive);
  EXPECT_GE(rig.wbc->plans_received(), plans);
  for (int j = 0; j < 18; ++j) {
    EXPECT_DOUBLE_EQ(rig.cmd.kd()[j], 4.0);
    EXPECT_EQ(rig.cmd.tau_ff()[j], 0.0);
    EXPECT_NEAR(rig.cmd.q_des()[j], q(7 + j), 1e-12);  // the joints measured when the stand began
  }
  // Standing lasts (no fall back to damping while the planner is away, even once the plan is stale).
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  ASSERT_TRUE(rig.PublishUntil(&rs, nullptr, false, [](const msg::JointCommand& c) { return true; }));
  EXPECT_TRUE(AllMode(rig.cmd, msg::JOINT_MODE_ACTIVE) && rig.cmd.kp()[0] == 200.0);
  EXPECT_GT(rig.wbc->stand_cycles(), 0u);
  // The planner is back: tracking again, fault cleared.
  ASSERT_TRUE(rig.PublishUntil(&rs, &plan, true, tracking)) << ToString(rig.wbc->fault());
  EXPECT_TRUE(testkit::WaitUntil([&] { return rig.wbc->fault() == WbcFault::kNone; }));
  EXPECT_FALSE(rig.host.AnyFailed());
}

// state_max_age_s: a RobotState stamped longer ago than that (the estimator is gone, its last sample keeps being
// the newest) gives damping although it arrived recently.
TEST(WbcComponent, StateOlderThanStateMaxAgeGivesDamping) {
  YAML::Node params = Params();
  params["state_max_age_s"] = 0.05;
  Rig rig(params);
  const Eigen::VectorXd q = StandingQ();
  msg::RobotState rs = StandingState(q);
  ASSERT_TRUE(testkit::WaitUntil([&] { return rig.state_pub->MatchedSubscriptions() > 0; }));
  msg::MpcPlan plan = StandingPlan(q, SteadyNowNs());
  auto tracking = [](const msg::JointCommand& c) { return AllMode(c, msg::JOINT_MODE_ACTIVE) && c.kp()[0] == 0.0; };
  // Fresh stamps: tracking.
  ASSERT_TRUE(testkit::WaitUntil([&] {
    rs.header().stamp_ns(SteadyNowNs());
    plan.t0_ns(SteadyNowNs());
    rig.state_pub->Publish(rs);
    rig.plan_pub->Publish(plan);
    return rig.cmd_sub.Latest(rig.cmd) && tracking(rig.cmd);
  }, std::chrono::seconds(60))) << ToString(rig.wbc->fault());
  // Stamped 1 s ago, still arriving: damping, "stale robot state".
  ASSERT_TRUE(testkit::WaitUntil([&] {
    rs.header().stamp_ns(SteadyNowNs() - 1'000'000'000ull);
    plan.t0_ns(SteadyNowNs());
    rig.state_pub->Publish(rs);
    rig.plan_pub->Publish(plan);
    return rig.cmd_sub.Latest(rig.cmd) && AllMode(rig.cmd, msg::JOINT_MODE_DAMPING);
  }, std::chrono::seconds(60)));
  EXPECT_EQ(rig.wbc->fault(), WbcFault::kStaleState);
  EXPECT_NE(std::string(rig.wbc->fault_detail()).find("state_max_age_s"), std::string::npos);
  EXPECT_FALSE(rig.host.AnyFailed());
}

// Step() with a new plan to copy and validate, evaluation with the WBC solve, and publication: no heap allocation.
// Fast DDS threads of the process may allocate at any time (discovery, heartbeats), so the count is taken over
// single steps and the smallest count of many trials must be zero; an allocation in Step() itself would show in
// every trial.
TEST(WbcComponent, StepAllocatesNothing) {
  testkit::ShmGuard shm;
  Participant test_side("test", testkit::IsolatedTransport());
  Publisher<msg::RobotState> state_pub(test_side, "/alma/robot_state", QosProfile::kState);
  Publisher<msg::MpcPlan> plan_pub(test_side, "/alma/mpc_plan", QosProfile::kPlan);
  Subscription<msg::MpcPlan> plan_echo(test_side, "/alma/mpc_plan", QosProfile::kPlan);
  Participant host_side("host", testkit::IsolatedTransport());
  WbcComponent wbc(ComponentContext{"wbc", "wbc", &host_side});
  // The plan hold is wall-clock time here: a trial is about 35 ms, but the asynchronous plan writer can miss the
  // component's reader for a few trials in a slow moment; 0.45 s (below plan_timeout_s) keeps such a moment from
  // reading as a lost planner (one CI run saw kPlanLost with the default 0.2 s).
  YAML::Node params = Params();
  params["plan_hold_s"] = 0.45;
  ASSERT_TRUE(wbc.Configure(params, "<test>")) << wbc.LastError();
  ASSERT_TRUE(wbc.Activate()) << wbc.LastError();
  const Eigen::VectorXd q = StandingQ();
  const msg::RobotState rs = StandingState(q);
  msg::MpcPlan plan = StandingPlan(q, SteadyNowNs());
  ASSERT_TRUE(testkit::WaitUntil([&] { return state_pub.MatchedSubscriptions() > 1 || plan_pub.MatchedSubscriptions() > 1; }));
  StepContext step;
  step.period_s = 1.0 / 400;
  // Warm-up until active.
  ASSERT_TRUE(testkit::WaitUntil([&] {
    state_pub.Publish(rs);
    plan.t0_ns(SteadyNowNs());
    plan_pub.Publish(plan);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    step.now_ns = SteadyNowNs();
    wbc.StepOnce(step);
    ++step.cycle;
    return wbc.fault() == WbcFault::kNone && wbc.active_cycles() > 3;
  }));
  size_t fewest = ~size_t{0};
  for (int trial = 0; trial < 30 && fewest > 0; ++trial) {
    state_pub.Publish(rs);
    plan.t0_ns(SteadyNowNs());
    const uint64_t echoed = plan_echo.Count();
    plan_pub.Publish(plan);
    ASSERT_TRUE(testkit::WaitUntil([&] { return plan_echo.Count() > echoed; }));
    std::this_thread::sleep_for(std::chrono::milliseconds(30));  // the component's reader has it too
    const uint64_t received = wbc.plans_received();
    step.now_ns = SteadyNowNs();
    alma::testing::StartCountingAllocations();
    const StepStatus status = wbc.StepOnce(step);
    const size_t n = alma::testing::StopCountingAllocations();
    ++step.cycle;
    ASSERT_TRUE(status.ok()) << status.message;
    ASSERT_EQ(wbc.fault(), WbcFault::kNone) << wbc.fault_detail();
    if (wbc.plans_received() > received) fewest = std::min(fewest, n);  // a step that copied a new plan
  }
  EXPECT_EQ(fewest, 0u);
  wbc.Shutdown();
}

#ifdef ALMA_WBC_TEST_WITH_PLANNER
// The real planner (door_push_arm: one ARM_EE point, a 1-DoF door) feeding the WBC in one process: the WBC
// accepts its plans (layout nx 32 / nu 35, clock, contacts, gains) and commands the standing robot with finite
// torques within the limits.
TEST(WbcComponent, ConsumesTheRealPlannersPlan) {
  testkit::ShmGuard shm;
  Participant test_side("test", testkit::IsolatedTransport());
  Subscription<msg::JointCommand> cmd_sub(test_side, "/alma/joint_command", QosProfile::kCommand);
  Subscription<msg::MpcPlan> plan_sub(test_side, "/alma/mpc_plan", QosProfile::kPlan);
  std::mutex status_mutex;
  msg::ComponentStatus wbc_status{};
  Subscription<msg::ComponentStatus> status_sub(test_side, kComponentStatusTopic, QosProfile::kStatus,
                                                [&](const msg::ComponentStatus& st) {
                                                  if (std::string(st.name()) != "wbc") return;
                                                  std::lock_guard<std::mutex> lock(status_mutex);
                                                  wbc_status = st;
                                                });
  Participant host_side("host", testkit::IsolatedTransport());
  ComponentHost host(host_side);
  host.Add({"planner", "planner", YAML::Load("scenario: door_push_arm"), "<test>", ""});
  auto* wbc = dynamic_cast<WbcComponent*>(&host.Add({"wbc", "wbc", Params(), "<test>", ""}));
  ASSERT_NE(wbc, nullptr);
  host.Start();
  // The state writer is created once the host's readers exist, and the test waits until both (planner, WBC) have
  // matched it. Created before the host participant, it now and then (about 1 in 10 runs) never matched the
  // readers of that second participant of the same process, while the reverse direction (plans) did (Fast DDS
  // 2.9.1; docs/runtime.md).
  Publisher<msg::RobotState> state_pub(test_side, "/alma/robot_state", QosProfile::kState);
  ASSERT_TRUE(testkit::WaitUntil([&] { return state_pub.MatchedSubscriptions() >= 2; }, std::chrono::seconds(30)))
      << "RobotState readers matched: " << state_pub.MatchedSubscriptions();
  const planner::Scenario s = planner::LoadScenario("door_push_arm");
  const planner::PlannerConfig c = planner::ResolveRobotDefaults(AlmaC(), s.planner);
  Eigen::VectorXd q = AlmaC().Neutral();
  q.head<3>() = c.base_position;
  q.tail(18) = c.nominal_joints;
  const msg::RobotState rs = StandingState(q);
  msg::JointCommand cmd{};
  const bool active = testkit::WaitUntil([&] {
    state_pub.Publish(rs);
    return plan_sub.Count() >= 3 && cmd_sub.Latest(cmd) && AllMode(cmd, msg::JOINT_MODE_ACTIVE);
  }, std::chrono::seconds(120), std::chrono::milliseconds(20));
  msg::MpcPlan plan;
  if (plan_sub.Latest(plan))
    std::printf("planner plan: nodes %u nx %u nu %u gains %d status %d\n", plan.nodes(), plan.nx(), plan.nu(),
                plan.has_gains() ? 1 : 0, plan.solver_status());
  ASSERT_TRUE(active) << "plans " << plan_sub.Count() << ", fault: " << ToString(wbc->fault()) << ": "
                      << wbc->fault_detail();
  // Finite torques within the URDF limits. (The knee torques are not compared with the static estimate here: the
  // plan's feedback K (x - x*) redistributes the planned foot forces, since this measured robot does not move
  // along the plan.)
  for (int j = 0; j < 18; ++j) {
    EXPECT_TRUE(std::isfinite(cmd.tau_ff()[j])) << j;
    EXPECT_LE(std::abs(cmd.tau_ff()[j]), AlmaC().effort_limit()(j) * (1 + 1e-6)) << j;
  }
  for (const char* knee : {"LF_KFE", "RF_KFE", "LH_KFE", "RH_KFE"})
    std::printf("%s: tau_ff %.2f N m\n", knee, cmd.tau_ff()[AlmaC().JointIndex(knee)]);
  // Loop timings of the WBC with real plans (informative: printed, not asserted).
  const uint64_t active_at = wbc->active_cycles();
  testkit::WaitUntil([&] {
    state_pub.Publish(rs);
    std::lock_guard<std::mutex> lock(status_mutex);
    return wbc->active_cycles() > active_at + 400 && wbc_status.cycles() > 400;
  }, std::chrono::seconds(30));
  {
    std::lock_guard<std::mutex> lock(status_mutex);
    std::printf("wbc loop: rate %.0f Hz, cycles %llu, overruns %llu, step median %.1f us, max %.1f us (last window)\n",
                wbc_status.rate_hz(), static_cast<unsigned long long>(wbc_status.cycles()),
                static_cast<unsigned long long>(wbc_status.overruns()), wbc_status.loop_median_us(),
                wbc_status.loop_max_us());
  }
  host.RequestStop();
  host.Join();
  EXPECT_FALSE(host.AnyFailed());
}
#endif

TEST(WbcComponent, BadParametersFailConfigure) {
  Participant p("host", testkit::IsolatedTransport());
  ComponentHost host(p);
  Component& wbc = host.Add({"wbc", "wbc", YAML::Node(), "<test>", ""});
  EXPECT_FALSE(wbc.Configure(YAML::Load("manipulation_frames: [NO_SUCH_FRAME]"), "<test>"));
  EXPECT_NE(wbc.LastError().find("NO_SUCH_FRAME"), std::string::npos) << wbc.LastError();
  EXPECT_FALSE(wbc.Configure(YAML::Load("urdf: /no/such/file.urdf"), "<test>"));
  EXPECT_FALSE(wbc.Configure(YAML::Load("rate_hz: 0"), "<test>"));
  // Release timing of a held ball: one frame, name and landing height per object; the object must be a ball.
  EXPECT_FALSE(wbc.Configure(YAML::Load("{object_dofs: [3], release_objects: [0], release_frames: [ARM_EE]}"), "<test>"));
  EXPECT_NE(wbc.LastError().find("release_names"), std::string::npos) << wbc.LastError();
  EXPECT_FALSE(wbc.Configure(YAML::Load("{object_dofs: [1], release_objects: [0], release_frames: [ARM_EE], "
                                        "release_names: [ball], release_landing_heights: [0.05]}"), "<test>"));
  EXPECT_NE(wbc.LastError().find("is not a ball"), std::string::npos) << wbc.LastError();
  EXPECT_FALSE(wbc.Configure(YAML::Load("{object_dofs: [3], release_objects: [0], release_frames: [ARM_HAND], "
                                        "release_names: [ball], release_landing_heights: [0.05]}"), "<test>"));
  EXPECT_NE(wbc.LastError().find("ARM_HAND"), std::string::npos) << wbc.LastError();
  EXPECT_TRUE(wbc.Configure(YAML::Load("{object_dofs: [3], release_objects: [0], release_frames: [ARM_EE], "
                                       "release_names: [ball], release_landing_heights: [0.05]}"), "<test>"))
      << wbc.LastError();
}

}  // namespace
}  // namespace alma::wbc
