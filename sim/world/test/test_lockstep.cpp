// Sim component + joint driver (backend: sim) composed in one process over DDS: lockstep determinism (full
// trajectories), standing under the driver's PD, SimClock/truth/JointState/Imu topics, real-time mode.
#include <gtest/gtest.h>

#include <filesystem>
#include <atomic>
#include <cstring>
#include <fstream>
#include <mutex>
#include <thread>

#include "alma/joint_driver/joint_driver_component.hpp"
#include "alma/joint_driver/limits.hpp"
#include "alma/runtime/testing.hpp"
#include "alma/sim/sim_component.hpp"

// The runtime's test harness namespace is being renamed (testing -> testkit): accept either.
namespace alma::runtime {
namespace testing {}
namespace testkit {}
}  // namespace alma::runtime

namespace alma::sim {
namespace {

namespace rt = alma::runtime;
namespace tk {
using namespace alma::runtime::testing;
using namespace alma::runtime::testkit;
}  // namespace tk
const std::string kSrc = ALMA_SOURCE_DIR;
const std::string kUrdf = kSrc + "/config/robot/alma_c.urdf";

std::string WriteWorld(std::uint64_t seed) {
  const std::string path = std::string(ALMA_BINARY_DIR) + "/test_lockstep_world_" + std::to_string(seed) + "_" +
                           std::to_string(::getpid()) + ".yaml";
  std::ofstream f(path);
  f << "world: {dt: 0.001, seed: " << seed << "}\nground: {friction: 0.8}\n"
    << "robot:\n  urdf: " << kUrdf << "\n  base_position: [0, 0, 0.6]\n  place_on_ground: true\n"
    << "  initial_joints: {LF_HFE: 0.6, LF_KFE: -1.2, RF_HFE: 0.6, RF_KFE: -1.2, LH_HFE: -0.6, LH_KFE: 1.2, "
       "RH_HFE: -0.6, RH_KFE: 1.2}\n"
    << "objects:\n  - {kind: door, name: door, position: [1.1, 0.45, 0], yaw: -1.5707963267948966, stiffness: 5}\n"
    << "sensors:\n  encoders: {q: {stddev: 0.0005}, qd: {stddev: 0.005}, tau: {stddev: 0.1}}\n"
    << "  imu: {angular_velocity: {stddev: 0.002}, linear_acceleration: {stddev: 0.02}}\n";
  return path;
}

// Standing command in the ALMA C joint order.
msg::JointCommand StandCommand() {
  msg::JointCommand c{};
  const auto& names = joint_driver::AlmaJointNames();
  for (size_t j = 0; j < msg::NUM_JOINTS; ++j) {
    const std::string& n = names[j];
    const bool leg = n.rfind("ARM_", 0) != 0, big_arm = n == "ARM_SH_FLE" || n == "ARM_EL_FLE";
    double q = 0.0;
    if (n.find("HFE") != std::string::npos) q = n[1] == 'F' ? 0.6 : -0.6;
    if (n.find("KFE") != std::string::npos) q = n[1] == 'F' ? -1.2 : 1.2;
    c.mode()[j] = msg::JOINT_MODE_ACTIVE;
    c.q_des()[j] = q;
    c.kp()[j] = leg ? 400.0 : (big_arm ? 300.0 : 10.0);
    c.kd()[j] = leg ? 10.0 : (big_arm ? 5.0 : 0.05);
  }
  return c;
}

struct RunResult {
  std::vector<double> trajectory;
  std::uint64_t steps = 0;
  std::uint64_t joint_states = 0, clocks = 0, truths = 0;
  msg::RobotState last_truth{};
  msg::JointState last_state{};
};

RunResult RunSim(rt::Participant& p, std::uint64_t seed, const std::string& mode, double duration) {
  const std::string world = WriteWorld(seed);
  joint_driver::JointDriverComponent driver({"joint_driver", "joint_driver", &p});
  SimComponent sim({"sim", "sim", &p});
  YAML::Node dp;
  dp["urdf"] = kUrdf;
  dp["command_timeout_s"] = 0.0;
  EXPECT_TRUE(driver.Configure(dp, "<test>")) << driver.LastError();
  EXPECT_TRUE(driver.Activate()) << driver.LastError();
  rt::Subscription<msg::JointState> states(p, "/alma/joint_state", rt::QosProfile::kSensor);
  rt::Subscription<msg::SimClock> clock(p, "/alma/sim/clock", rt::QosProfile::kStatus);
  rt::Subscription<msg::RobotState> truth(p, "/alma/sim/truth/robot", rt::QosProfile::kState);
  // The command must be in the driver before step 0 (a constant command keeps the run deterministic).
  rt::Publisher<msg::JointCommand> cmd(p, "/alma/joint_command", rt::QosProfile::kCommand);
  const msg::JointCommand c = StandCommand();
  EXPECT_TRUE(tk::WaitUntil([&] {
    cmd.Publish(c);
    return driver.CommandsReceived() > 0;
  }));
  YAML::Node sp;
  sp["world"] = world;
  sp["mode"] = mode;
  sp["duration_s"] = duration;
  sp["record_trajectory"] = true;
  EXPECT_TRUE(sim.Configure(sp, "<test>")) << sim.LastError();
  EXPECT_TRUE(sim.Activate()) << sim.LastError();
  EXPECT_TRUE(tk::WaitUntil([&] { return sim.Finished(); }, std::chrono::minutes(5)));
  tk::WaitUntil([&] { return states.Count() > 0 && clock.Count() > 0 && truth.Count() > 0; });
  sim.Deactivate();
  driver.Deactivate();
  RunResult r;
  r.trajectory = sim.Trajectory();
  r.steps = sim.Steps();
  r.joint_states = states.Count();
  r.clocks = clock.Count();
  r.truths = truth.Count();
  truth.Latest(r.last_truth);
  states.Latest(r.last_state);
  sim.Shutdown();
  driver.Shutdown();
  std::filesystem::remove(world);
  return r;
}

class Lockstep : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(kUrdf)) GTEST_SKIP() << kUrdf << " missing";
  }
  tk::ShmGuard shm_;
};

TEST_F(Lockstep, SameSeedIdenticalJointTrajectories) {
  rt::Participant p("test_lockstep", tk::IsolatedTransport());
  const double T = 2.0;
  const RunResult a = RunSim(p, 7, "lockstep", T);
  const RunResult b = RunSim(p, 7, "lockstep", T);
  const RunResult c = RunSim(p, 8, "lockstep", T);
  ASSERT_EQ(a.steps, 2000u);
  ASSERT_EQ(a.trajectory.size(), 2000u * 18u);
  // Full trajectories, bitwise.
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  EXPECT_EQ(a.trajectory, b.trajectory);
  EXPECT_NE(a.trajectory, c.trajectory);  // another seed, other sensor noise
  // Topics flowed; the robot stood under the driver's PD (ground truth from the sim).
  EXPECT_GT(a.joint_states, 0u);
  EXPECT_GT(a.clocks, 0u);
  EXPECT_GT(a.truths, 0u);
  EXPECT_TRUE(a.last_truth.valid());
  EXPECT_GT(a.last_truth.base_position()[2], 0.4);
  EXPECT_LT(std::abs(a.last_truth.base_position()[0]), 0.03);
  EXPECT_NEAR(a.last_state.q()[1], 0.6, 0.1);  // LF_HFE
  for (int f = 0; f < 4; ++f) EXPECT_TRUE(a.last_truth.contact()[f]) << "foot " << f;  // feet on the ground
  EXPECT_FALSE(a.last_truth.contact()[4]);                                            // ARM_EE free
  double fz = 0.0;
  for (int f = 0; f < 4; ++f) fz += a.last_truth.contact_force()[3 * f + 2];
  EXPECT_GT(fz, 400.0);  // about m g = 557 N, give or take the standing dynamics
}

TEST_F(Lockstep, RealTimeModeSteps) {
  rt::Participant p("test_realtime", tk::IsolatedTransport());
  const RunResult r = RunSim(p, 1, "realtime", 0.5);
  EXPECT_EQ(r.steps, 500u);
  EXPECT_GT(r.last_truth.base_position()[2], 0.4);
}

TEST_F(Lockstep, BadWorldFailsConfigure) {
  rt::Participant p("test_bad", tk::IsolatedTransport());
  SimComponent sim({"sim", "sim", &p});
  YAML::Node sp;
  sp["world"] = "/nonexistent/world.yaml";
  EXPECT_FALSE(sim.Configure(sp, "<test>"));
  EXPECT_NE(sim.LastError().find("/nonexistent/world.yaml"), std::string::npos) << sim.LastError();
}

// A further lockstep participant: the sim waits for its answer on /alma/sim/lockstep_ack at every due step.
TEST_F(Lockstep, WaitsForEveryParticipant) {
  rt::Participant p("test_participant", tk::IsolatedTransport());
  const std::string world = WriteWorld(3);
  joint_driver::JointDriverComponent driver({"joint_driver", "joint_driver", &p});
  SimComponent sim({"sim", "sim", &p});
  YAML::Node dp;
  dp["urdf"] = kUrdf;
  ASSERT_TRUE(driver.Configure(dp, "<test>")) << driver.LastError();
  ASSERT_TRUE(driver.Activate());
  // The fake participant answers every second step (period 2) until step 40, then falls silent.
  rt::Publisher<msg::SimClock> ack(p, "/alma/sim/lockstep_ack", rt::QosProfile::kState);
  std::atomic<std::uint64_t> last_seen{0};
  rt::Subscription<msg::SimClock> clock(p, "/alma/sim/clock", rt::QosProfile::kStatus, [&](const msg::SimClock& c) {
    last_seen.store(c.step());
    if (c.step() <= 40 && c.step() % 2 == 0) {
      msg::SimClock a{};
      rt::FillHeader(a.header(), c.sim_time_ns(), c.step(), "planner_fake");
      a.step(c.step());
      ack.Publish(a);
    }
  });
  YAML::Node sp;
  sp["world"] = world;
  sp["mode"] = "lockstep";
  sp["lockstep_participants"] = std::vector<std::string>{"planner_fake"};
  sp["lockstep_periods"] = std::vector<int>{2};
  sp["lockstep_timeout_s"] = 0.2;
  ASSERT_TRUE(sim.Configure(sp, "<test>")) << sim.LastError();
  ASSERT_TRUE(tk::WaitUntil([&] { return ack.MatchedSubscriptions() > 0 && clock.MatchedPublishers() > 0; }));
  ASSERT_TRUE(sim.Activate());
  // Steps 0..41 are answered (41 is odd: not due); step 42 is due and never answered.
  EXPECT_TRUE(tk::WaitUntil([&] { return sim.Steps() >= 42; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(600));  // re-sends happen, no further step
  EXPECT_EQ(sim.Steps(), 42u);
  EXPECT_EQ(last_seen.load(), 42u);
  sim.Shutdown();
  driver.Shutdown();
  std::filesystem::remove(world);
}

// lockstep_drop_timeout_s: a participant that answered and then falls silent is dropped (the sim steps on without
// it, ComponentStatus says so); when it answers again it is waited for again. The test's own participant is in
// lockstep_keep: it is never dropped, so holding its answer pauses the simulation.
TEST_F(Lockstep, DropsASilentParticipantAndWaitsForItAgainWhenItAnswers) {
  tk::ShmGuard shm;
  rt::Participant p("test_drop", tk::IsolatedTransport());
  const std::string world = WriteWorld(4);
  joint_driver::JointDriverComponent driver({"joint_driver", "joint_driver", &p});
  SimComponent sim({"sim", "sim", &p});
  YAML::Node dp;
  dp["urdf"] = kUrdf;
  ASSERT_TRUE(driver.Configure(dp, "<test>")) << driver.LastError();
  ASSERT_TRUE(driver.Activate());
  rt::Publisher<msg::SimClock> ack(p, "/alma/sim/lockstep_ack", rt::QosProfile::kState);
  std::atomic<bool> fake_answers{true};
  std::atomic<std::uint64_t> keeper_until{1000000};  // the kept participant answers steps below this
  std::atomic<std::uint64_t> last_tick{0};
  auto answer = [&](const msg::SimClock& c, const char* name) {
    msg::SimClock a{};
    rt::FillHeader(a.header(), c.sim_time_ns(), c.step(), name);
    a.step(c.step());
    ack.Publish(a);
  };
  std::mutex tick_mutex;
  msg::SimClock newest{};
  rt::Subscription<msg::SimClock> clock(p, "/alma/sim/clock", rt::QosProfile::kStatus, [&](const msg::SimClock& c) {
    last_tick.store(c.step());
    {
      std::lock_guard<std::mutex> lock(tick_mutex);
      newest = c;
    }
    if (fake_answers.load()) answer(c, "fake");
    if (c.step() < keeper_until.load()) answer(c, "keeper");
  });
  auto answer_newest = [&](const char* name) {  // an answer outside the tick callback (the keeper resuming)
    msg::SimClock c;
    {
      std::lock_guard<std::mutex> lock(tick_mutex);
      c = newest;
    }
    answer(c, name);
  };
  YAML::Node sp;
  sp["world"] = world;
  sp["mode"] = "lockstep";
  sp["lockstep_participants"] = std::vector<std::string>{"fake", "keeper"};
  sp["lockstep_keep"] = std::vector<std::string>{"keeper"};
  sp["lockstep_timeout_s"] = 0.2;
  sp["lockstep_drop_timeout_s"] = 0.5;
  ASSERT_TRUE(sim.Configure(sp, "<test>")) << sim.LastError();
  ASSERT_TRUE(tk::WaitUntil([&] { return ack.MatchedSubscriptions() > 0 && clock.MatchedPublishers() > 0; }));
  ASSERT_TRUE(sim.Activate());
  ASSERT_TRUE(tk::WaitUntil([&] { return sim.Steps() >= 50; }));
  EXPECT_EQ(sim.Drops(), 0u);
  EXPECT_EQ(sim.LastErrorCode(), 0);

  // The fake falls silent (as a SIGKILLed process): after 0.5 s it is dropped and the sim steps on.
  fake_answers.store(false);
  const std::uint64_t silent_at = sim.Steps();
  ASSERT_TRUE(tk::WaitUntil([&] { return sim.Drops() == 1u; }));
  ASSERT_TRUE(tk::WaitUntil([&] { return sim.Steps() > silent_at + 100; }));
  EXPECT_EQ(sim.DroppedParticipants(), 1);
  EXPECT_EQ(sim.LastErrorCode(), kLockstepDropFaultCode);
  EXPECT_NE(sim.LastError().find("'fake'"), std::string::npos) << sim.LastError();

  // The kept participant holds its answer: the sim pauses (never dropped), re-sending the step.
  keeper_until.store(sim.Steps() + 20);
  ASSERT_TRUE(tk::WaitUntil([&] { return sim.Steps() == keeper_until.load(); }));
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));  // > 2 drop timeouts
  EXPECT_EQ(sim.Steps(), keeper_until.load());
  EXPECT_EQ(sim.Drops(), 1u);

  // The fake answers again (a restarted process): it rejoins and is waited for again.
  answer_newest("fake");
  ASSERT_TRUE(tk::WaitUntil([&] { return sim.Rejoins() == 1u && sim.DroppedParticipants() == 0; }));
  EXPECT_EQ(sim.LastErrorCode(), 0);
  fake_answers.store(true);
  keeper_until.store(1000000);
  const std::uint64_t resumed_at = sim.Steps();
  answer_newest("keeper");
  ASSERT_TRUE(tk::WaitUntil([&] { return sim.Steps() > resumed_at + 50; }));
  EXPECT_EQ(sim.Drops(), 1u);
  // Waited for: silent again, the sim stops until the drop timeout, then drops it a second time.
  fake_answers.store(false);
  ASSERT_TRUE(tk::WaitUntil([&] { return sim.Drops() == 2u; }));
  EXPECT_EQ(sim.LastErrorCode(), kLockstepDropFaultCode);
  sim.Shutdown();
  driver.Shutdown();
  std::filesystem::remove(world);
}

// A participant that never answered is waited for (the start of the stack), drop timeout or not; lockstep_keep
// must name participants.
TEST_F(Lockstep, NeverAnsweredParticipantIsNotDropped) {
  tk::ShmGuard shm;
  rt::Participant p("test_never", tk::IsolatedTransport());
  const std::string world = WriteWorld(5);
  joint_driver::JointDriverComponent driver({"joint_driver", "joint_driver", &p});
  SimComponent sim({"sim", "sim", &p});
  YAML::Node dp;
  dp["urdf"] = kUrdf;
  ASSERT_TRUE(driver.Configure(dp, "<test>")) << driver.LastError();
  ASSERT_TRUE(driver.Activate());
  YAML::Node sp;
  sp["world"] = world;
  sp["mode"] = "lockstep";
  sp["lockstep_participants"] = std::vector<std::string>{"late"};
  sp["lockstep_keep"] = std::vector<std::string>{"nobody"};
  sp["lockstep_drop_timeout_s"] = 0.2;
  EXPECT_FALSE(sim.Configure(sp, "<test>"));
  EXPECT_NE(sim.LastError().find("lockstep_keep"), std::string::npos) << sim.LastError();
  sp.remove("lockstep_keep");
  ASSERT_TRUE(sim.Configure(sp, "<test>")) << sim.LastError();
  ASSERT_TRUE(sim.Activate());
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  EXPECT_EQ(sim.Steps(), 0u);
  EXPECT_EQ(sim.Drops(), 0u);
  sim.Shutdown();
  driver.Shutdown();
  std::filesystem::remove(world);
}

// `alma sim` runs a world on its own; a bad world file is a clear error.
TEST_F(Lockstep, AlmaSimCommand) {
  if (!std::filesystem::exists(tk::AlmaExecutable())) GTEST_SKIP() << "alma executable not built";
  std::string out;
  const int rc = tk::RunCommand({tk::AlmaExecutable(), "sim", kSrc + "/config/worlds/alma_c_door.yaml",
                                          "--lockstep", "--duration", "0.5"},
                                         &out, std::chrono::minutes(3));
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("500 steps"), std::string::npos) << out;
  const std::string bad = std::string(ALMA_BINARY_DIR) + "/test_bad_world_" + std::to_string(::getpid()) + ".yaml";
  {
    std::ofstream f(bad);
    f << "robot: {urdf: " << kUrdf << "}\nobjects:\n  - {kind: door, mass: -3}\n";
  }
  const int rc_bad = tk::RunCommand({tk::AlmaExecutable(), "sim", bad, "--duration", "0.1"}, &out);
  EXPECT_EQ(rc_bad, 2) << out;
  EXPECT_NE(out.find("objects[0].mass"), std::string::npos) << out;
  std::filesystem::remove(bad);
}

// The example launch file composes sim + joint driver and runs under `alma launch`.
TEST_F(Lockstep, LaunchFileRuns) {
  if (!std::filesystem::exists(tk::AlmaExecutable())) GTEST_SKIP() << "alma executable not built";
  const std::string launch = kSrc + "/config/worlds/sim_door.launch.yaml";
  std::string out;
  EXPECT_EQ(tk::RunCommand({tk::AlmaExecutable(), "launch", launch, "--check"}, &out), 0) << out;
  EXPECT_EQ(tk::RunCommand({tk::AlmaExecutable(), "launch", launch, "--duration", "3"}, &out, std::chrono::minutes(2)), 0)
      << out;
}

// Grasp commands over DDS (docs/sim.md, "Grasp"): the held ball is reported held at the start; a release of an
// unknown object or of a free ball is a fault (ComponentStatus 702), not a crash, and the world steps on; the release
// of the held ball drops it (truth: RELEASED, with the step's time), a repeat changes nothing.
TEST_F(Lockstep, GraspCommandsReleaseTheHeldBallAndRejectUnknownObjects) {
  rt::Participant p("test_grasp", tk::IsolatedTransport());
  const std::string world = std::string(ALMA_BINARY_DIR) + "/test_lockstep_grasp_" + std::to_string(::getpid()) + ".yaml";
  std::ofstream(world) << "world: {dt: 0.001}\nrobot: {urdf: " << kUrdf << ", base_position: [0, 0, 0.6], "
                       << "place_on_ground: true}\nobjects:\n"
                       << "  - {kind: ball, name: free, radius: 0.05, mass: 0.5, position: [2, 0, 0.05]}\n"
                       << "  - {kind: ball, name: held, radius: 0.05, mass: 0.5, attached_to: ARM_EE}\n";
  std::mutex m;
  std::vector<msg::Grasp> truth;
  rt::Subscription<msg::Grasp> truth_sub(p, "/alma/sim/truth/grasp", rt::QosProfile::kStatus, [&](const msg::Grasp& g) {
    std::lock_guard<std::mutex> lock(m);
    truth.push_back(g);
  });
  rt::Publisher<msg::Grasp> cmd(p, "/alma/grasp_command", rt::QosProfile::kStatus);
  SimComponent sim({"sim", "sim", &p});
  YAML::Node sp;
  sp["world"] = world;
  sp["mode"] = "realtime";
  sp["real_time_factor"] = 1.0;
  ASSERT_TRUE(sim.Configure(sp, "<test>")) << sim.LastError();
  ASSERT_TRUE(tk::WaitUntil([&] { return cmd.MatchedSubscriptions() > 0 && truth_sub.MatchedPublishers() > 0; }));
  ASSERT_TRUE(sim.Activate());
  ASSERT_TRUE(tk::WaitUntil([&] {
    std::lock_guard<std::mutex> lock(m);
    return !truth.empty();
  }));
  {
    std::lock_guard<std::mutex> lock(m);
    EXPECT_STREQ(truth[0].name().data(), "held");
    EXPECT_STREQ(truth[0].frame().data(), "ARM_EE");
    EXPECT_EQ(truth[0].state(), msg::GRASP_HELD);
  }
  auto send = [&](const char* name, std::uint32_t id) {
    msg::Grasp g{};
    std::strncpy(g.name().data(), name, g.name().size() - 1);
    g.object_id(id);
    g.state(msg::GRASP_RELEASED);
    cmd.Publish(g);
  };
  send("no_such_ball", 0);
  EXPECT_TRUE(tk::WaitUntil([&] { return sim.LastErrorCode() == kGraspCommandFaultCode; }));
  const std::uint64_t steps = sim.Steps();
  EXPECT_TRUE(tk::WaitUntil([&] { return sim.Steps() > steps + 20; })) << "the world stopped after a bad command";
  EXPECT_TRUE(sim.GetWorld()->Held(1));
  send("", 7);  // by index: no object 7
  send("free", 0);  // a ball that was never held
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_TRUE(sim.GetWorld()->Held(1));
  send("held", 0);
  ASSERT_TRUE(tk::WaitUntil([&] {
    std::lock_guard<std::mutex> lock(m);
    return truth.size() >= 2;
  }));
  send("held", 0);  // a repeat: nothing more
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  sim.Deactivate();
  {
    std::lock_guard<std::mutex> lock(m);
    ASSERT_EQ(truth.size(), 2u);
    EXPECT_STREQ(truth[1].name().data(), "held");
    EXPECT_EQ(truth[1].state(), msg::GRASP_RELEASED);
    EXPECT_EQ(truth[1].object_id(), 1u);
    EXPECT_GT(truth[1].header().stamp_ns(), 0u);
  }
  EXPECT_FALSE(sim.GetWorld()->Held(1));
  EXPECT_EQ(sim.State(), rt::LifecycleState::kInactive) << "a bad grasp command must not stop the simulator";
  sim.Shutdown();
  std::filesystem::remove(world);
}

}  // namespace
}  // namespace alma::sim
