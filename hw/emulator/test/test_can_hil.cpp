// The CAN path in the loop with Bullet, composed in one process: sim (lockstep) -> /alma/sim/joint_encoders ->
// can_emulator (hil) -> STATUS frames on six user-space buses -> joint_driver (backend: can, event driven on STATUS
// sets) -> COMMAND frames -> emulator applies the impedance law -> /alma/sim/motor_torque -> next step.
// A fixed stand command (PD about the default pose) must hold ALMA C standing, every step answered in lockstep.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "alma/emulator/emulator_component.hpp"
#include "alma/joint_driver/can_backend.hpp"
#include "alma/joint_driver/joint_driver_component.hpp"
#include "alma/joint_driver/limits.hpp"
#include "alma/runtime/testing.hpp"
#include "alma/sim/sim_component.hpp"

namespace alma::emulator {
namespace {

namespace rt = alma::runtime;
namespace tk = alma::runtime::testkit;
const std::string kSrc = ALMA_SOURCE_DIR;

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

TEST(CanHil, StandsInLockstepThroughTheEmulator) {
  tk::ShmGuard shm;
  const std::string prefix = "hil" + std::to_string(::getpid()) + "/";
  rt::Participant p("test_can_hil", tk::IsolatedTransport());
  EmulatorComponent emu({"can_emulator", "can_emulator", &p});
  YAML::Node ep;
  ep["config"] = kSrc + "/config/hw/alma_c_can.yaml";
  ep["mode"] = "hil";
  ep["user_prefix"] = prefix;
  ASSERT_TRUE(emu.Configure(ep, "<test>")) << emu.LastError();
  ASSERT_TRUE(emu.Activate()) << emu.LastError();
  joint_driver::JointDriverComponent driver({"joint_driver", "joint_driver", &p});
  YAML::Node dp;
  dp["backend"] = "can";
  dp["urdf"] = kSrc + "/config/robot/alma_c.urdf";
  dp["command_timeout_s"] = 0.0;
  dp["can"]["config"] = kSrc + "/config/hw/alma_c_can.yaml";
  dp["can"]["cycle"] = "status";
  dp["can"]["user_prefix"] = prefix;
  dp["can"]["status_timeout_s"] = 0.5;  // lockstep: time does not run while we wait
  ASSERT_TRUE(driver.Configure(dp, "<test>")) << driver.LastError();
  ASSERT_TRUE(driver.Activate()) << driver.LastError();
  rt::Publisher<msg::JointCommand> cmd(p, "/alma/joint_command", rt::QosProfile::kCommand);
  rt::Subscription<msg::RobotState> truth(p, "/alma/sim/truth/robot", rt::QosProfile::kState);
  rt::Subscription<msg::JointState> states(p, "/alma/joint_state", rt::QosProfile::kSensor);
  rt::Subscription<msg::Imu> imu(p, "/alma/imu", rt::QosProfile::kSensor);
  const msg::JointCommand c = StandCommand();
  ASSERT_TRUE(tk::WaitUntil([&] {
    cmd.Publish(c);
    return driver.CommandsReceived() > 0;
  }));
  sim::SimComponent sim({"sim", "sim", &p});
  YAML::Node sp;
  sp["world"] = kSrc + "/config/worlds/alma_c_stand.yaml";
  sp["mode"] = "lockstep";
  sp["duration_s"] = 2.0;
  sp["lockstep_timeout_s"] = 0.2;
  ASSERT_TRUE(sim.Configure(sp, "<test>")) << sim.LastError();
  ASSERT_TRUE(sim.Activate()) << sim.LastError();
  ASSERT_TRUE(tk::WaitUntil([&] { return sim.Finished(); }, std::chrono::minutes(4)));
  EXPECT_EQ(sim.Steps(), 2000u);
  EXPECT_GE(emu.StepsAnswered(), 2000u);
  msg::RobotState r{};
  ASSERT_TRUE(tk::WaitUntil([&] { return truth.Latest(r) && r.valid(); }));
  EXPECT_GT(r.base_position()[2], 0.4);  // standing
  EXPECT_LT(std::abs(r.base_position()[0]), 0.05);
  for (int f = 0; f < 4; ++f) EXPECT_TRUE(r.contact()[f]) << "foot " << f;
  msg::JointState js{};
  ASSERT_TRUE(states.Latest(js));
  EXPECT_NEAR(js.q()[1], 0.6, 0.1);  // LF_HFE, from the STATUS frames
  EXPECT_GT(js.header().stamp_ns(), 1900000000ull);  // simulation time (from the IMU topic)
  for (size_t j = 0; j < msg::NUM_JOINTS; ++j)
    EXPECT_EQ(js.fault()[j] & (joint_driver::kFaultActuatorSilent | joint_driver::kFaultActuatorFault |
                               joint_driver::kFaultSafetyDamping | joint_driver::kFaultCommandRejected), 0) << j;
  msg::Imu im{};
  ASSERT_TRUE(imu.Latest(im));
  EXPECT_TRUE(im.orientation_valid());  // the IMU reached the driver (not on CAN)
  EXPECT_EQ(driver.LastErrorCode(), 0) << driver.LastError();
  EXPECT_EQ(driver.Can()->Stats().missing, 0u);
  sim.Deactivate();
  driver.Deactivate();
  emu.Deactivate();
  sim.Shutdown();
  driver.Shutdown();
  emu.Shutdown();
}

}  // namespace
}  // namespace alma::emulator
