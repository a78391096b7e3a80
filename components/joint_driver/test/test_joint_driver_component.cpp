// Joint driver component with backend: sim over DDS, the test playing the simulator: modes, law (2.19),
// command timeout, JointState/Imu outputs.
#include <gtest/gtest.h>

#include <atomic>
#include <mutex>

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
        }) {}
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
  std::uint64_t answered_ = 0;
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
