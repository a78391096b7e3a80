// Joint driver component with backend: sim over DDS, the test playing the simulator: modes, law (2.19),
// command timeout (measurement time and driver cycles), JointState/Imu outputs.
#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <thread>

#include "alma/joint_driver/joint_driver_component.hpp"
#include "alma/runtime/testing.hpp"

// The runtime's test harness namespace is being renamed (testing -> testkit): accept either.
namespace alma::runtime {
namespace testing {}
namespace testkit {}
}  // namespace alma::runtime

namespace alma::joint_driver {
namespace {

namespace rt = alma::runtime;
namespace tk {
using namespace alma::runtime::testing;
using namespace alma::runtime::testkit;
}  // namespace tk

class FakeSim {
 public:
  explicit FakeSim(rt::Participant& p)
      : enc_(p, "/alma/sim/joint_encoders", rt::QosProfile::kState),
        imu_(p, "/alma/sim/imu", rt::QosProfile::kState),
        torque_(p, "/alma/sim/motor_torque", rt::QosProfile::kState, [this](const msg::JointCommand& m) {
          std::lock_guard<std::mutex> lock(mutex_);
          last_ = m;
          answered_ = m.header().seq() + 1;
          ++answers_;
        }) {}
  // Re-sends step k (as a lockstep simulator does after lockstep_timeout_s) and waits for one more answer.
  bool Resend(std::uint64_t k, double q, double qd, msg::JointCommand& answer) {
    std::uint64_t before = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      before = answers_;
    }
    msg::JointState s{};
    rt::FillHeader(s.header(), k * 1000000ull, k, "base");
    for (size_t j = 0; j < msg::NUM_JOINTS; ++j) s.q()[j] = q, s.qd()[j] = qd;
    enc_.Publish(s);
    return tk::WaitUntil([&] {
      std::lock_guard<std::mutex> lock(mutex_);
      if (answers_ == before) return false;
      answer = last_;
      return true;
    });
  }
  // Publishes step k (q, qd for every joint) and waits for the driver's answer; returns the torques.
  bool Step(std::uint64_t k, double q, double qd, msg::JointCommand& answer) {
    msg::Imu imu{};
    rt::FillHeader(imu.header(), k * 1000000ull, k, "base");
    imu.orientation()[3] = 1.0;
    imu.angular_velocity()[2] = 0.25;
    imu.orientation_valid(true);
    imu_.Publish(imu);
    msg::JointState s{};
    rt::FillHeader(s.header(), k * 1000000ull, k, "base");
    for (size_t j = 0; j < msg::NUM_JOINTS; ++j) s.q()[j] = q, s.qd()[j] = qd;
    return tk::WaitUntil([&] {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (answered_ > k) {
          answer = last_;
          return true;
        }
      }
      enc_.Publish(s);  // re-send until answered (discovery may still be running)
      return false;
    });
  }

 private:
  rt::Publisher<msg::JointState> enc_;
  rt::Publisher<msg::Imu> imu_;
  std::mutex mutex_;
  msg::JointCommand last_{};
  std::uint64_t answered_ = 0, answers_ = 0;
  rt::Subscription<msg::JointCommand> torque_;
};

TEST(JointDriverComponent, ModesLawTimeoutAndOutputs) {
  tk::ShmGuard shm;
  rt::Participant p("test_joint_driver", tk::IsolatedTransport());
  JointDriverComponent driver({"joint_driver", "joint_driver", &p});
  YAML::Node params;
  params["tau_max"] = std::vector<double>(msg::NUM_JOINTS, 50.0);
  params["qd_max"] = std::vector<double>(msg::NUM_JOINTS, 8.0);
  params["kd_damping"] = 3.0;
  params["command_timeout_s"] = 0.01;  // 10 steps of 1 ms
  params["command_timeout_cycles"] = 0;  // the measurement-time limit alone (cycles: next test)
  ASSERT_TRUE(driver.Configure(params, "<test>")) << driver.LastError();
  ASSERT_TRUE(driver.Activate());
  FakeSim sim(p);
  rt::Publisher<msg::JointCommand> cmd(p, "/alma/joint_command", rt::QosProfile::kCommand);
  rt::Subscription<msg::JointState> state(p, "/alma/joint_state", rt::QosProfile::kSensor);
  rt::Subscription<msg::Imu> imu(p, "/alma/imu", rt::QosProfile::kSensor);
  msg::JointCommand answer{};
  std::uint64_t k = 0;

  // No command yet: idle mode damping, tau = -3 qd.
  ASSERT_TRUE(sim.Step(k++, 0.1, 2.0, answer));
  EXPECT_DOUBLE_EQ(answer.tau_ff()[0], -6.0);

  // Active command: (2.19) per joint; joint 1 saturates at tau_max; joint 2 disabled; joint 3 damping.
  msg::JointCommand c{};
  for (size_t j = 0; j < msg::NUM_JOINTS; ++j) {
    c.mode()[j] = msg::JOINT_MODE_ACTIVE;
    c.q_des()[j] = 0.3;
    c.qd_des()[j] = 1.0;
    c.tau_ff()[j] = 2.0;
    c.kp()[j] = 100.0;
    c.kd()[j] = 4.0;
  }
  c.kp()[1] = 1000.0;
  c.mode()[2] = msg::JOINT_MODE_DISABLED;
  c.mode()[3] = msg::JOINT_MODE_DAMPING;
  ASSERT_TRUE(tk::WaitUntil([&] {
    cmd.Publish(c);
    return driver.CommandsReceived() > 0;
  }));
  ASSERT_TRUE(sim.Step(k++, 0.1, 2.0, answer));
  EXPECT_DOUBLE_EQ(answer.tau_ff()[0], 2.0 + 100.0 * (0.3 - 0.1) + 4.0 * (1.0 - 2.0));
  EXPECT_DOUBLE_EQ(answer.tau_ff()[1], 50.0);
  EXPECT_DOUBLE_EQ(answer.tau_ff()[2], 0.0);
  EXPECT_DOUBLE_EQ(answer.tau_ff()[3], -6.0);
  ASSERT_TRUE(state.WaitForCount(1, tk::kGenerousTimeout));
  ASSERT_TRUE(imu.WaitForCount(1, tk::kGenerousTimeout));
  msg::JointState js{};
  ASSERT_TRUE(tk::WaitUntil([&] { return state.Latest(js) && js.header().stamp_ns() == 1000000ull; }));
  EXPECT_DOUBLE_EQ(js.q()[0], 0.1);
  EXPECT_DOUBLE_EQ(js.qd()[0], 2.0);
  EXPECT_TRUE(js.fault()[1] & kFaultTorqueLimited);
  msg::Imu im{};
  ASSERT_TRUE(imu.Latest(im));
  EXPECT_DOUBLE_EQ(im.angular_velocity()[2], 0.25);

  // No new command for more than 10 ms of measurement time: damping on every joint.
  for (int i = 0; i < 15; ++i) ASSERT_TRUE(sim.Step(k++, 0.1, 2.0, answer));
  for (size_t j = 0; j < msg::NUM_JOINTS; ++j) EXPECT_DOUBLE_EQ(answer.tau_ff()[j], -6.0) << j;
  driver.Shutdown();
}

// The cycle watchdog (command_timeout_cycles, default 3): a command is followed on the cycle it arrives and the
// next two; on the third cycle without a new command every joint is in damping (tau = -kd_damping qd, fault bit,
// ComponentStatus code) until a new command arrives. A re-sent simulator step is not a new cycle.
TEST(JointDriverComponent, CommandWatchdogCountsDriverCycles) {
  tk::ShmGuard shm;
  rt::Participant p("test_joint_driver_watchdog", tk::IsolatedTransport());
  JointDriverComponent driver({"joint_driver", "joint_driver", &p});
  YAML::Node params;
  params["tau_max"] = std::vector<double>(msg::NUM_JOINTS, 50.0);
  params["qd_max"] = std::vector<double>(msg::NUM_JOINTS, 8.0);
  params["kd_damping"] = 3.0;
  params["command_timeout_s"] = 10.0;  // far away: the cycle limit (default 3) acts
  ASSERT_TRUE(driver.Configure(params, "<test>")) << driver.LastError();
  ASSERT_TRUE(driver.Activate());
  FakeSim sim(p);
  rt::Publisher<msg::JointCommand> cmd(p, "/alma/joint_command", rt::QosProfile::kCommand);
  rt::Subscription<msg::JointState> state(p, "/alma/joint_state", rt::QosProfile::kSensor);
  msg::JointCommand c{};
  for (size_t j = 0; j < msg::NUM_JOINTS; ++j) {
    c.mode()[j] = msg::JOINT_MODE_ACTIVE;
    c.tau_ff()[j] = 1.5;
  }
  // Publishes one command and waits until the driver has it (and nothing else is in flight).
  auto send = [&] {
    const std::uint64_t before = driver.CommandsReceived();
    ASSERT_TRUE(tk::WaitUntil([&] {
      if (driver.CommandsReceived() == before) cmd.Publish(c);
      return driver.CommandsReceived() > before;
    }));
    std::uint64_t n = 0;
    ASSERT_TRUE(tk::WaitUntil([&] {  // stable for 100 ms
      n = driver.CommandsReceived();
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      return driver.CommandsReceived() == n;
    }));
  };
  auto fault_bit = [&](std::uint64_t k) {
    msg::JointState js{};
    EXPECT_TRUE(tk::WaitUntil([&] { return state.Latest(js) && js.header().stamp_ns() == k * 1000000ull; })) << k;
    bool all = true, any = false;
    for (size_t j = 0; j < msg::NUM_JOINTS; ++j) {
      const bool b = js.fault()[j] & kFaultCommandTimeout;
      all = all && b;
      any = any || b;
    }
    EXPECT_EQ(all, any) << "step " << k << ": the watchdog bit is set on every joint or none";
    return all;
  };
  msg::JointCommand answer{};
  std::uint64_t k = 0;
  ASSERT_TRUE(sim.Step(k++, 0.1, 2.0, answer));  // no command yet: idle damping, not the watchdog
  EXPECT_FALSE(fault_bit(k - 1));
  EXPECT_EQ(driver.CommandTimeouts(), 0u);

  send();
  for (int age = 0; age < 3; ++age) {  // the cycle it arrives and the next two: followed
    ASSERT_TRUE(sim.Step(k++, 0.1, 2.0, answer));
    EXPECT_DOUBLE_EQ(answer.tau_ff()[0], 1.5) << "age " << age;
    EXPECT_FALSE(fault_bit(k - 1)) << "age " << age;
    if (age == 1) {  // re-sent steps are not driver cycles
      for (int r = 0; r < 3; ++r) ASSERT_TRUE(sim.Resend(k - 1, 0.1, 2.0, answer));
      EXPECT_DOUBLE_EQ(answer.tau_ff()[0], 1.5);
    }
  }
  EXPECT_FALSE(driver.CommandTimedOut());
  ASSERT_TRUE(sim.Step(k++, 0.1, 2.0, answer));  // third cycle without a new command: damping
  for (size_t j = 0; j < msg::NUM_JOINTS; ++j) EXPECT_DOUBLE_EQ(answer.tau_ff()[j], -6.0) << j;
  EXPECT_TRUE(fault_bit(k - 1));
  EXPECT_TRUE(driver.CommandTimedOut());
  EXPECT_EQ(driver.CommandTimeouts(), 1u);
  EXPECT_EQ(driver.LastErrorCode(), kCommandTimeoutFaultCode);
  EXPECT_NE(driver.LastError().find("watchdog"), std::string::npos) << driver.LastError();
  EXPECT_EQ(driver.State(), rt::LifecycleState::kActive);
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(sim.Step(k++, 0.1, 2.0, answer));
    EXPECT_DOUBLE_EQ(answer.tau_ff()[0], -6.0);
  }

  send();  // commands resume: followed at once, the fault clears
  ASSERT_TRUE(sim.Step(k++, 0.1, 2.0, answer));
  EXPECT_DOUBLE_EQ(answer.tau_ff()[0], 1.5);
  EXPECT_FALSE(fault_bit(k - 1));
  EXPECT_FALSE(driver.CommandTimedOut());
  EXPECT_EQ(driver.LastErrorCode(), 0);
  driver.Shutdown();
}

TEST(JointDriverComponent, BadParametersAreClearErrors) {
  rt::Participant p("test_joint_driver_bad", tk::IsolatedTransport());
  {
    JointDriverComponent driver({"joint_driver", "joint_driver", &p});
    YAML::Node params;
    params["backend"] = "can";
    params["tau_max"] = std::vector<double>(msg::NUM_JOINTS, 50.0);
    params["qd_max"] = std::vector<double>(msg::NUM_JOINTS, 8.0);
    EXPECT_FALSE(driver.Configure(params, "<test>"));
    EXPECT_NE(driver.LastError().find("backend"), std::string::npos) << driver.LastError();
  }
  {
    JointDriverComponent driver({"joint_driver", "joint_driver", &p});
    YAML::Node params;  // neither urdf nor limits
    EXPECT_FALSE(driver.Configure(params, "<test>"));
    EXPECT_NE(driver.LastError().find("tau_max"), std::string::npos) << driver.LastError();
  }
  {
    JointDriverComponent driver({"joint_driver", "joint_driver", &p});
    YAML::Node params;
    params["urdf"] = "/nonexistent/robot.urdf";
    EXPECT_FALSE(driver.Configure(params, "<test>"));
    EXPECT_NE(driver.LastError().find("/nonexistent/robot.urdf"), std::string::npos) << driver.LastError();
  }
}

}  // namespace
}  // namespace alma::joint_driver
