// The CAN path in the loop with Bullet, composed in one process: sim (lockstep) -> /alma/sim/joint_encoders ->
// can_emulator (hil) -> STATUS frames on six user-space buses -> joint_driver (backend: can, event driven on STATUS
// sets) -> COMMAND frames -> emulator applies the impedance law -> /alma/sim/motor_torque -> next step.
// A fixed stand command (PD about the default pose) must hold ALMA C standing, every step answered in lockstep.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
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

struct StandRun {
  std::uint64_t steps = 0, answered = 0, missing = 0;
  int error_code = 0;
  std::string error;
  msg::RobotState truth{};
  msg::JointState state{};
  bool imu_valid = false;
};

// 2 s of lockstep standing under StandCommand(), through the CAN path (can = true) or the sim backend.
StandRun Stand(bool can, const std::string& prefix) {
  StandRun out;
  rt::Participant p(can ? "test_can_hil" : "test_can_hil_sim", tk::IsolatedTransport());
  EmulatorComponent emu({"can_emulator", "can_emulator", &p});
  if (can) {
    YAML::Node ep;
    ep["config"] = kSrc + "/config/hw/alma_c_can.yaml";
    ep["mode"] = "hil";
    ep["user_prefix"] = prefix;
    ep["urdf"] = kSrc + "/config/robot/alma_c.urdf";  // the same stable PD as the sim backend's driver
    EXPECT_TRUE(emu.Configure(ep, "<test>")) << emu.LastError();
    EXPECT_TRUE(emu.Activate()) << emu.LastError();
  }
  joint_driver::JointDriverComponent driver({"joint_driver", "joint_driver", &p});
  YAML::Node dp;
  dp["urdf"] = kSrc + "/config/robot/alma_c.urdf";
  dp["command_timeout_s"] = 0.0;
  if (can) {
    dp["backend"] = "can";
    dp["can"]["config"] = kSrc + "/config/hw/alma_c_can.yaml";
    dp["can"]["cycle"] = "status";
    dp["can"]["user_prefix"] = prefix;
    dp["can"]["status_timeout_s"] = 0.5;  // lockstep: time does not run while we wait
  }
  EXPECT_TRUE(driver.Configure(dp, "<test>")) << driver.LastError();
  EXPECT_TRUE(driver.Activate()) << driver.LastError();
  rt::Publisher<msg::JointCommand> cmd(p, "/alma/joint_command", rt::QosProfile::kCommand);
  rt::Subscription<msg::RobotState> truth(p, "/alma/sim/truth/robot", rt::QosProfile::kState);
  rt::Subscription<msg::JointState> states(p, "/alma/joint_state", rt::QosProfile::kSensor);
  rt::Subscription<msg::Imu> imu(p, "/alma/imu", rt::QosProfile::kSensor);
  const msg::JointCommand c = StandCommand();
  EXPECT_TRUE(tk::WaitUntil([&] {
    cmd.Publish(c);
    return driver.CommandsReceived() > 0;
  }));
  sim::SimComponent sim({"sim", "sim", &p});
  YAML::Node sp;
  sp["world"] = kSrc + "/config/worlds/alma_c_stand.yaml";
  sp["mode"] = "lockstep";
  sp["duration_s"] = 2.0;
  sp["lockstep_timeout_s"] = 0.2;
  EXPECT_TRUE(sim.Configure(sp, "<test>")) << sim.LastError();
  EXPECT_TRUE(sim.Activate()) << sim.LastError();
  EXPECT_TRUE(tk::WaitUntil([&] { return sim.Finished(); }, std::chrono::minutes(4)));
  out.steps = sim.Steps();
  out.answered = emu.StepsAnswered();
  tk::WaitUntil([&] { return truth.Latest(out.truth) && out.truth.valid() && states.Latest(out.state); });
  msg::Imu im{};
  out.imu_valid = imu.Latest(im) && im.orientation_valid();
  out.error_code = driver.LastErrorCode();
  out.error = driver.LastError();
  if (can) out.missing = driver.Can()->Stats().missing;
  sim.Deactivate();
  driver.Deactivate();
  sim.Shutdown();
  driver.Shutdown();
  emu.Shutdown();
  return out;
}

TEST(CanHil, StandsInLockstepThroughTheEmulator) {
  tk::ShmGuard shm;
  const StandRun r = Stand(true, "hil" + std::to_string(::getpid()) + "/");
  EXPECT_EQ(r.steps, 2000u);
  EXPECT_GE(r.answered, 2000u);
  EXPECT_GT(r.truth.base_position()[2], 0.4);  // standing
  EXPECT_LT(std::abs(r.truth.base_position()[0]), 0.05);
  for (int f = 0; f < 4; ++f) EXPECT_TRUE(r.truth.contact()[f]) << "foot " << f;
  EXPECT_NEAR(r.state.q()[1], 0.6, 0.1);                 // LF_HFE, from the STATUS frames
  EXPECT_GT(r.state.header().stamp_ns(), 1900000000ull);  // simulation time (from the IMU topic)
  for (size_t j = 0; j < msg::NUM_JOINTS; ++j)
    EXPECT_EQ(r.state.fault()[j] & (joint_driver::kFaultActuatorSilent | joint_driver::kFaultActuatorFault |
                                    joint_driver::kFaultSafetyDamping | joint_driver::kFaultCommandRejected), 0) << j;
  EXPECT_TRUE(r.imu_valid);  // the IMU reached the driver (not on CAN)
  EXPECT_EQ(r.error_code, 0) << r.error;
  EXPECT_EQ(r.missing, 0u);
  // The same run with backend: sim: the CAN path (fixed point, the law in the emulated actuators) ends within
  // millimetres and milliradians of it.
  const StandRun s = Stand(false, "");
  EXPECT_EQ(s.steps, 2000u);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r.truth.base_position()[i], s.truth.base_position()[i], 0.005) << i;
  for (size_t j = 0; j < msg::NUM_JOINTS; ++j) EXPECT_NEAR(r.state.q()[j], s.state.q()[j], 0.01) << j;
  double dp = 0, dq = 0;
  for (int i = 0; i < 3; ++i) dp = std::max(dp, std::abs(r.truth.base_position()[i] - s.truth.base_position()[i]));
  for (size_t j = 0; j < msg::NUM_JOINTS; ++j) dq = std::max(dq, std::abs(r.state.q()[j] - s.state.q()[j]));
  std::printf("CAN path vs backend sim after 2 s: base position %.2e m, joints %.2e rad (max abs difference)\n", dp, dq);
}

}  // namespace
}  // namespace alma::emulator
