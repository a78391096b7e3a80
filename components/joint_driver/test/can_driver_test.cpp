// Joint driver with backend: can against the actuator emulator (hw/emulator) over the user-space bus, with the
// 18 actuators of config/hw/alma_c_can.yaml on six buses. In the "stepped" tests the emulator runs in its external
// (hardware-in-the-loop) mode and the test plays the simulator, one step at a time, so that every cycle is
// counted exactly: watchdog, rejected commands and fault injection (dropped, corrupted and malformed frames, a
// silent actuator, an actuator fault, bus-off) with damping within 3 cycles and the fault on ComponentStatus.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <condition_variable>
#include <fstream>
#include <thread>

#include "alma/can/config.hpp"
#include "alma/emulator/emulator.hpp"
#include "alma/joint_driver/can_backend.hpp"
#include "alma/joint_driver/joint_driver_component.hpp"
#include "alma/joint_driver/limits.hpp"
#include "alma/runtime/host.hpp"
#include "alma/runtime/registry.hpp"
#include "alma/runtime/testing.hpp"
#include "alma/testing/allocation_counter.hpp"

namespace alma::joint_driver {
namespace {

namespace rt = alma::runtime;
namespace tk = alma::runtime::testkit;
const std::string kConfig = std::string(ALMA_SOURCE_DIR) + "/config/hw/alma_c_can.yaml";
constexpr int kN = static_cast<int>(msg::NUM_JOINTS);

std::string Prefix(const char* test) { return std::string("jd") + std::to_string(::getpid()) + "/" + test + "/"; }

YAML::Node DriverParams(const std::string& prefix, const std::string& cycle) {
  YAML::Node p;
  p["backend"] = "can";
  p["urdf"] = std::string(ALMA_SOURCE_DIR) + "/config/robot/alma_c.urdf";
  p["can"]["config"] = kConfig;
  p["can"]["user_prefix"] = prefix;
  p["can"]["cycle"] = cycle;
  p["can"]["imu_topic"] = "";
  p["can"]["connect_timeout_s"] = 3.0;
  p["can"]["status_timeout_s"] = 0.05;
  p["kd_damping"] = 2.0;
  p["command_timeout_s"] = 0.002;  // 2 cycles
  return p;
}

msg::JointCommand Command(double q, double kp, double kd) {
  msg::JointCommand c{};
  for (int j = 0; j < kN; ++j) {
    c.mode()[j] = msg::JOINT_MODE_ACTIVE;
    c.q_des()[j] = q;
    c.kp()[j] = kp;
    c.kd()[j] = kd;
    c.tau_ff()[j] = 0.5;
  }
  return c;
}

// The test plays the simulator for an emulator in external mode: one step = joint states in, torques out.
class SteppedRig {
 public:
  explicit SteppedRig(const char* name, double command_timeout_s = 0.002)
      : prefix_(Prefix(name)), p_(std::string("test_can_") + name, tk::IsolatedTransport()) {
    const can::CanConfig config = can::LoadCanConfig(kConfig);
    emulator::EmulatorOptions o;
    o.user_prefix = prefix_;
    o.external = true;
    o.command_timeout_s = 0.5;
    emu_ = std::make_unique<emulator::Emulator>(config, o);
    emu_->SetTorqueCallback([this](std::uint64_t step, const double*, int) {
      std::lock_guard<std::mutex> lock(mutex_);
      answered_ = step + 1;
      cv_.notify_all();
    });
    emu_->Start();
    driver_ = std::make_unique<JointDriverComponent>(rt::ComponentContext{"joint_driver", "joint_driver", &p_});
    YAML::Node params = DriverParams(prefix_, "status");
    params["command_timeout_s"] = command_timeout_s;
    cmd_pub_ = std::make_unique<rt::Publisher<msg::JointCommand>>(p_, "/alma/joint_command", rt::QosProfile::kCommand);
    state_sub_ = std::make_unique<rt::Subscription<msg::JointState>>(p_, "/alma/joint_state", rt::QosProfile::kSensor);
    configured_ = driver_->Configure(params, "<test>");
  }
  ~SteppedRig() {
    driver_->Shutdown();
    emu_->Stop();
  }
  bool Ready() {
    if (!configured_ || !driver_->Activate()) return false;
    return true;
  }
  // Sends a command and waits until the driver has it (one new sample).
  void SendCommand(const msg::JointCommand& c) {
    const auto before = driver_->CommandsReceived();
    ASSERT_TRUE(tk::WaitUntil([&] {
      cmd_pub_->Publish(c);
      return driver_->CommandsReceived() > before;
    }, tk::kGenerousTimeout, std::chrono::milliseconds(2)))
        << "state " << static_cast<int>(driver_->State()) << " " << driver_->LastError() << " " << driver_->CommandsReceived();
  }
  // One simulator step: every joint at q, qd; returns when the emulator answered.
  bool Step(double q = 0.1, double qd = 0.5) {
    std::vector<double> qs(static_cast<size_t>(emu_->NumActuators()), q), qds(qs.size(), qd), taus(qs.size(), 0.0);
    const std::uint64_t k = step_++;
    emu_->SetStates(k, k * 1000000ull, qs.data(), qds.data(), taus.data());
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, std::chrono::seconds(20), [&] { return answered_ > k; });
  }
  // True when every answering actuator's latest COMMAND is damping (kp = 0, kd > 0).
  bool AllDamping(int except = -1) {
    for (int i = 0; i < emu_->NumActuators(); ++i) {
      if (i == except) continue;
      const auto a = emu_->Get(i);
      if (a.command.kp != 0.0 || !(a.command.kd > 0.0)) return false;
    }
    return true;
  }
  emulator::Emulator& emu() { return *emu_; }
  JointDriverComponent& driver() { return *driver_; }
  rt::Subscription<msg::JointState>& states() { return *state_sub_; }
  const std::string& prefix() const { return prefix_; }
  bool configured() const { return configured_; }

 private:
  tk::ShmGuard shm_;
  std::string prefix_;
  rt::Participant p_;
  std::unique_ptr<emulator::Emulator> emu_;
  std::unique_ptr<JointDriverComponent> driver_;
  std::unique_ptr<rt::Publisher<msg::JointCommand>> cmd_pub_;
  std::unique_ptr<rt::Subscription<msg::JointState>> state_sub_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t answered_ = 0, step_ = 0;
  bool configured_ = false;
};

int Index(emulator::Emulator& e, const char* joint) { return e.IndexOf(joint); }

TEST(CanDriver, ConfigureNamesTheActuatorsThatDoNotAnswer) {
  tk::ShmGuard shm;
  const std::string prefix = Prefix("missing");
  emulator::EmulatorOptions o;
  o.user_prefix = prefix;
  emulator::Emulator emu(can::LoadCanConfig(kConfig), o);
  emu.SetSilent(emu.IndexOf("LF_KFE"), true);
  emu.SetSilent(emu.IndexOf("ARM_WR_ROT"), true);
  emu.Start();
  rt::Participant p("test_can_missing", tk::IsolatedTransport());
  JointDriverComponent driver({"joint_driver", "joint_driver", &p});
  YAML::Node params = DriverParams(prefix, "driver");
  params["can"]["connect_timeout_s"] = 0.3;
  EXPECT_FALSE(driver.Configure(params, "<test>"));
  const std::string e = driver.LastError();
  EXPECT_NE(e.find("2 actuator(s)"), std::string::npos) << e;
  EXPECT_NE(e.find("LF_KFE (bus leg_lf user:leg_lf, node 3)"), std::string::npos) << e;
  EXPECT_NE(e.find("ARM_WR_ROT (bus arm_wrist user:arm_wrist, node 3)"), std::string::npos) << e;
  // Without a config: a clear error.
  JointDriverComponent d2({"joint_driver", "joint_driver", &p});
  YAML::Node bad = DriverParams(prefix, "driver");
  bad["can"]["config"] = "";
  EXPECT_FALSE(d2.Configure(bad, "<test>"));
  EXPECT_NE(d2.LastError().find("can.config"), std::string::npos) << d2.LastError();
  emu.Stop();
}

TEST(CanDriver, StandaloneCycleEnableCommandDampDisable) {
  tk::ShmGuard shm;
  const std::string prefix = Prefix("standalone");
  emulator::EmulatorOptions o;
  o.user_prefix = prefix;
  emulator::Emulator emu(can::LoadCanConfig(kConfig), o);
  emu.Start();
  rt::Participant p("test_can_standalone", tk::IsolatedTransport());
  JointDriverComponent driver({"joint_driver", "joint_driver", &p});
  YAML::Node params = DriverParams(prefix, "driver");
  params["command_timeout_s"] = 0.0;  // wall-clock cycles here: no watchdog
  params["can"]["max_missed"] = 50;   // a busy machine delays replies (not what this test is about)
  ASSERT_TRUE(driver.Configure(params, "<test>")) << driver.LastError();
  for (int i = 0; i < emu.NumActuators(); ++i) EXPECT_EQ(emu.Get(i).state, can::ActuatorState::kDisabled);
  rt::ComponentRegistry registry;
  // Hosted like in a launch file: Step() at rate_hz on its own thread.
  ASSERT_TRUE(driver.Activate()) << driver.LastError();
  for (int i = 0; i < emu.NumActuators(); ++i) EXPECT_EQ(emu.Get(i).state, can::ActuatorState::kEnabled);
  std::atomic<bool> run{true};
  std::thread loop([&] {
    rt::StepContext s;
    while (run.load()) {
      driver.StepOnce(s);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  rt::Publisher<msg::JointCommand> cmd(p, "/alma/joint_command", rt::QosProfile::kCommand);
  rt::Subscription<msg::JointState> states(p, "/alma/joint_state", rt::QosProfile::kSensor);
  const msg::JointCommand c = Command(0.3, 20.0, 1.0);
  // The actuators follow the impedance command: q -> q* + tau_ff / kp.
  const int lf_haa = emu.IndexOf("LF_HAA");
  EXPECT_TRUE(tk::WaitUntil([&] {
    cmd.Publish(c);
    const auto a = emu.Get(lf_haa);
    return std::abs(a.command.kp - 20.0) < 0.3 && std::abs(a.q - (0.3 + 0.5 / 20.0)) < 0.01;
  }));
  msg::JointState js{};
  EXPECT_TRUE(tk::WaitUntil([&] { return states.Latest(js) && std::abs(js.q()[0] - 0.325) < 0.01; }));
  EXPECT_EQ(js.fault()[0] & (kFaultActuatorSilent | kFaultActuatorFault | kFaultCommandRejected), 0);
  EXPECT_EQ(driver.LastErrorCode(), 0) << driver.LastError();
  run.store(false);
  loop.join();
  // Deactivate: damping, then DISABLE.
  ASSERT_TRUE(driver.Deactivate()) << driver.LastError();
  for (int i = 0; i < emu.NumActuators(); ++i) {
    const auto a = emu.Get(i);
    EXPECT_EQ(a.state, can::ActuatorState::kDisabled) << i;
    EXPECT_EQ(a.command.kp, 0.0) << i;  // the last command before DISABLE was damping
    EXPECT_GT(a.command.kd, 0.0) << i;
  }
  driver.Shutdown();
  emu.Stop();
}

TEST(CanDriver, WatchdogDampsWithinThreeCyclesOfALostCommandStream) {
  SteppedRig rig("watchdog");
  ASSERT_TRUE(rig.Ready()) << rig.driver().LastError();
  const msg::JointCommand c = Command(0.2, 100.0, 2.0);
  for (int k = 0; k < 10; ++k) {  // a fresh command every cycle
    rig.SendCommand(c);
    ASSERT_TRUE(rig.Step());
    EXPECT_NEAR(rig.emu().Get(0).command.kp, 100.0, 0.3) << k;
  }
  // The stream stops. command_timeout_s = 2 cycles: damping at the latest 3 cycles later.
  int damped_after = -1;
  for (int k = 1; k <= 6; ++k) {
    ASSERT_TRUE(rig.Step());
    if (damped_after < 0 && rig.AllDamping()) damped_after = k;
  }
  EXPECT_GE(damped_after, 1);
  EXPECT_LE(damped_after, 3);
  EXPECT_EQ(rig.driver().State(), rt::LifecycleState::kActive);
}

// The cycle watchdog (command_timeout_cycles, default 3) with the CAN backend: the measurement-time limit far away,
// the driver damps on exactly the third cycle without a new command, reports it, and follows a new command.
TEST(CanDriver, CycleWatchdogDampsOnTheThirdCycleAndFollowsANewCommand) {
  SteppedRig rig("cycles", 10.0);
  ASSERT_TRUE(rig.Ready()) << rig.driver().LastError();
  const msg::JointCommand c = Command(0.2, 100.0, 2.0);
  for (int k = 0; k < 5; ++k) {
    rig.SendCommand(c);
    ASSERT_TRUE(rig.Step());
  }
  int damped_after = -1;
  for (int k = 1; k <= 6; ++k) {
    ASSERT_TRUE(rig.Step());
    if (damped_after < 0 && rig.AllDamping()) damped_after = k;
  }
  EXPECT_EQ(damped_after, 3);
  EXPECT_TRUE(rig.driver().CommandTimedOut());
  EXPECT_EQ(rig.driver().LastErrorCode(), kCommandTimeoutFaultCode) << rig.driver().LastError();
  rig.SendCommand(c);
  ASSERT_TRUE(rig.Step());
  EXPECT_NEAR(rig.emu().Get(0).command.kp, 100.0, 0.3);
  EXPECT_FALSE(rig.driver().CommandTimedOut());
  EXPECT_EQ(rig.driver().LastErrorCode(), 0) << rig.driver().LastError();
}

TEST(CanDriver, RejectedCommandsAreNeverSent) {
  SteppedRig rig("reject", 0.0);
  ASSERT_TRUE(rig.Ready()) << rig.driver().LastError();
  msg::JointCommand c = Command(0.2, 100.0, 2.0);
  c.q_des()[0] = std::nan("");  // LF_HAA
  c.kp()[1] = -5;               // LF_HFE: negative gain
  c.tau_ff()[2] = 90;           // LF_KFE: beyond the URDF effort (80)
  c.q_des()[3] = 20;            // RF_HAA: outside the actuator's position range
  c.kd()[4] = 60;               // RF_HFE: beyond kd_max (50)
  c.tau_ff()[6] = 80.000001;    // LH_HAA: a QP output saturated at the limit: sent as 80
  rig.SendCommand(c);
  ASSERT_TRUE(rig.Step());
  ASSERT_TRUE(rig.Step());
  const char* joints[] = {"LF_HAA", "LF_HFE", "LF_KFE", "RF_HAA", "RF_HFE"};
  for (const char* j : joints) {
    const auto a = rig.emu().Get(Index(rig.emu(), j));
    EXPECT_EQ(a.command.kp, 0.0) << j;  // damping instead
    EXPECT_NEAR(a.command.kd, 2.0, 0.02) << j;
  }
  EXPECT_NEAR(rig.emu().Get(Index(rig.emu(), "RF_KFE")).command.kp, 100.0, 0.3);  // the others as commanded
  const auto lh_haa = rig.emu().Get(Index(rig.emu(), "LH_HAA")).command;
  EXPECT_NEAR(lh_haa.kp, 100.0, 0.3);
  EXPECT_NEAR(lh_haa.tau, 80.0, 0.05);
  msg::JointState js{};
  ASSERT_TRUE(tk::WaitUntil([&] { return rig.states().Latest(js) && js.header().seq() >= 1; }));
  for (int j = 0; j < 5; ++j) EXPECT_TRUE(js.fault()[j] & kFaultCommandRejected) << j;
  EXPECT_FALSE(js.fault()[5] & kFaultCommandRejected);
  EXPECT_EQ(rig.driver().LastErrorCode(), kCanFaultRejected);  // on ComponentStatus
  EXPECT_NE(rig.driver().LastError().find("rejected"), std::string::npos);
  // A good command clears the report.
  rig.SendCommand(Command(0.2, 100.0, 2.0));
  ASSERT_TRUE(rig.Step());
  ASSERT_TRUE(rig.Step());
  EXPECT_EQ(rig.driver().LastErrorCode(), 0);
  EXPECT_GT(rig.driver().Can()->Stats().rejected, 0u);
}

TEST(CanDriver, DroppedCorruptedAndMalformedFramesAreTolerated) {
  SteppedRig rig("lossy", 0.0);
  ASSERT_TRUE(rig.Ready()) << rig.driver().LastError();
  rig.SendCommand(Command(0.2, 100.0, 2.0));
  // One kind at a time; each pattern never hits the same actuator in two consecutive cycles.
  rig.emu().SetDropStatusEvery(10);  // 18 STATUS per cycle
  for (int k = 0; k < 50; ++k) ASSERT_TRUE(rig.Step()) << k;
  rig.emu().SetDropStatusEvery(0);
  rig.emu().SetMalformedStatusEvery(13);  // wrong DLC
  for (int k = 0; k < 50; ++k) ASSERT_TRUE(rig.Step()) << k;
  rig.emu().SetMalformedStatusEvery(0);
  rig.emu().SetCorruptEvery(7);  // CRC errors on the wire (3 STATUS per bus and cycle)
  for (int k = 0; k < 50; ++k) ASSERT_TRUE(rig.Step()) << k;
  rig.emu().SetCorruptEvery(0);
  const auto s = rig.driver().Can()->Stats();
  EXPECT_GT(s.missing, 100u);
  EXPECT_GT(s.bad_frames, 10u);
  EXPECT_GT(s.error_frames, 10u);
  EXPECT_EQ(rig.driver().Can()->FaultCode(), 0);  // one lost STATUS is held, not a fault
  EXPECT_NEAR(rig.emu().Get(0).command.kp, 100.0, 0.3);
  msg::JointState js{};
  ASSERT_TRUE(rig.states().Latest(js));
  for (int j = 0; j < kN; ++j) EXPECT_TRUE(std::isfinite(js.q()[j]));
}

void ExpectDampingWithinThreeCycles(SteppedRig& rig, int silent, int code, const std::string& words) {
  int damped_after = -1;
  for (int k = 1; k <= 6; ++k) {
    ASSERT_TRUE(rig.Step());
    if (damped_after < 0 && rig.AllDamping(silent)) damped_after = k;
  }
  EXPECT_GE(damped_after, 1);
  EXPECT_LE(damped_after, 3);
  EXPECT_EQ(rig.driver().LastErrorCode(), code);
  EXPECT_NE(rig.driver().LastError().find(words), std::string::npos) << rig.driver().LastError();
  EXPECT_EQ(rig.driver().State(), rt::LifecycleState::kActive);  // still running, in damping
  msg::JointState js{};
  ASSERT_TRUE(rig.states().Latest(js));
  for (int j = 0; j < kN; ++j) EXPECT_TRUE(js.fault()[j] & kFaultSafetyDamping) << j;
}

TEST(CanDriver, SilentActuatorDampsAllJoints) {
  SteppedRig rig("silent", 0.0);
  ASSERT_TRUE(rig.Ready()) << rig.driver().LastError();
  rig.SendCommand(Command(0.2, 100.0, 2.0));
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(rig.Step());
  EXPECT_FALSE(rig.AllDamping());
  const int i = Index(rig.emu(), "LF_KFE");
  rig.emu().SetSilent(i, true);
  ExpectDampingWithinThreeCycles(rig, i, kCanFaultSilent, "LF_KFE (bus leg_lf user:leg_lf, node 3) stopped answering");
}

TEST(CanDriver, ActuatorFaultDampsAllJoints) {
  SteppedRig rig("fault", 0.0);
  ASSERT_TRUE(rig.Ready()) << rig.driver().LastError();
  rig.SendCommand(Command(0.2, 100.0, 2.0));
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(rig.Step());
  const int i = Index(rig.emu(), "ARM_EL_FLE");
  rig.emu().InjectFault(i, can::kFaultOverTemperature);
  ExpectDampingWithinThreeCycles(rig, i, kCanFaultActuator, "ARM_EL_FLE (bus arm_shoulder user:arm_shoulder, node 3) reports a fault");
}

TEST(CanDriver, BusOffDampsAllJoints) {
  SteppedRig rig("busoff", 0.0);
  ASSERT_TRUE(rig.Ready()) << rig.driver().LastError();
  rig.SendCommand(Command(0.2, 100.0, 2.0));
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(rig.Step());
  ASSERT_TRUE(can::InjectUserBusOff("leg_rf", 300, rig.prefix()));
  // The RF actuators cannot hear the driver while their bus is off: check the other joints.
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  int damped_after = -1;
  for (int k = 1; k <= 6; ++k) {
    ASSERT_TRUE(rig.Step());
    bool all = true;
    for (int a = 0; a < rig.emu().NumActuators(); ++a) {
      if (rig.emu().JointOf(a).rfind("RF_", 0) == 0) continue;
      all &= rig.emu().Get(a).command.kp == 0.0;
    }
    if (damped_after < 0 && all) damped_after = k;
  }
  EXPECT_GE(damped_after, 1);
  EXPECT_LE(damped_after, 3);
  EXPECT_EQ(rig.driver().LastErrorCode(), kCanFaultBusOff);
  EXPECT_NE(rig.driver().LastError().find("leg_rf"), std::string::npos) << rig.driver().LastError();
}

// Hosted like in a launch file: the latched fault reaches /alma/component_status (error_code, last_error) while the
// component stays active.
TEST(CanDriver, FaultIsPublishedOnComponentStatus) {
  tk::ShmGuard shm;
  const std::string prefix = Prefix("status");
  emulator::EmulatorOptions o;
  o.user_prefix = prefix;
  o.external = true;
  emulator::Emulator emu(can::LoadCanConfig(kConfig), o);
  std::mutex m;
  std::condition_variable cv;
  std::uint64_t answered = 0;
  emu.SetTorqueCallback([&](std::uint64_t step, const double*, int) {
    std::lock_guard<std::mutex> lock(m);
    answered = step + 1;
    cv.notify_all();
  });
  emu.Start();
  rt::Participant p("test_can_status", tk::IsolatedTransport());
  std::mutex sm;
  msg::ComponentStatus last{};
  rt::Subscription<msg::ComponentStatus> status(p, rt::kComponentStatusTopic, rt::QosProfile::kStatus,
                                                [&](const msg::ComponentStatus& s) {
                                                  if (s.name() != "joint_driver") return;
                                                  std::lock_guard<std::mutex> lock(sm);
                                                  last = s;
                                                });
  auto latest = [&] {
    std::lock_guard<std::mutex> lock(sm);
    return last;
  };
  rt::ComponentHost host(p);
  YAML::Node params = DriverParams(prefix, "status");
  params["command_timeout_s"] = 0.0;
  host.Add(std::make_unique<JointDriverComponent>(rt::ComponentContext{"joint_driver", "joint_driver", &p}), params, "<test>");
  host.Start();
  ASSERT_TRUE(tk::WaitUntil([&] { return latest().state() == msg::LIFECYCLE_ACTIVE; }));
  std::vector<double> z(static_cast<size_t>(emu.NumActuators()), 0.0);
  auto step = [&](std::uint64_t k) {
    emu.SetStates(k, k * 1000000ull, z.data(), z.data(), z.data());
    std::unique_lock<std::mutex> lock(m);
    return cv.wait_for(lock, std::chrono::seconds(20), [&] { return answered > k; });
  };
  std::uint64_t k = 0;
  for (; k < 10; ++k) ASSERT_TRUE(step(k));
  EXPECT_EQ(latest().error_code(), 0);
  emu.SetSilent(emu.IndexOf("RH_HAA"), true);
  ASSERT_TRUE(tk::WaitUntil([&] {
    if (k < 2000) step(k++);
    return latest().error_code() == kCanFaultSilent;
  }));
  const msg::ComponentStatus s = latest();
  EXPECT_EQ(s.state(), msg::LIFECYCLE_ACTIVE);
  EXPECT_NE(std::string(s.last_error().c_str()).find("RH_HAA (bus leg_rh user:leg_rh, node 1) stopped answering"), std::string::npos)
      << s.last_error();
  host.RequestStop();
  host.Join();
  emu.Stop();
}

// The emulator in its own process (`alma run can_emulator`): the buses join across processes.
TEST(CanDriver, EmulatorInAnotherProcess) {
  tk::ShmGuard shm;
  const std::string prefix = Prefix("process");
  const std::string params = std::string(ALMA_BINARY_DIR) + "/can_emulator_" + std::to_string(::getpid()) + ".yaml";
  {
    std::ofstream f(params);
    f << "config: " << kConfig << "\nmode: standalone\nuser_prefix: " << prefix << "\n";
  }
  tk::ChildProcess emu({tk::AlmaExecutable(), "run", "can_emulator", "--params", params});
  rt::Participant p("test_can_process", tk::IsolatedTransport());
  JointDriverComponent driver({"joint_driver", "joint_driver", &p});
  YAML::Node dp = DriverParams(prefix, "driver");
  dp["command_timeout_s"] = 0.0;
  dp["can"]["max_missed"] = 50;
  dp["can"]["connect_timeout_s"] = 20.0;  // the child may still be starting
  ASSERT_TRUE(driver.Configure(dp, "<test>")) << driver.LastError();
  ASSERT_TRUE(driver.Activate()) << driver.LastError();
  rt::Subscription<msg::JointState> states(p, "/alma/joint_state", rt::QosProfile::kSensor);
  rt::Publisher<msg::JointCommand> cmd(p, "/alma/joint_command", rt::QosProfile::kCommand);
  const msg::JointCommand c = Command(-0.4, 30.0, 1.5);
  rt::StepContext s;
  msg::JointState js{};
  EXPECT_TRUE(tk::WaitUntil([&] {
    cmd.Publish(c);
    driver.StepOnce(s);
    return states.Latest(js) && std::abs(js.q()[0] - (-0.4 + 0.5 / 30.0)) < 0.01;
  }, tk::kGenerousTimeout, std::chrono::milliseconds(1)));
  EXPECT_EQ(driver.LastErrorCode(), 0) << driver.LastError();
  ASSERT_TRUE(driver.Deactivate());
  driver.Shutdown();
  std::remove(params.c_str());
}

// The driver's CAN cycle (close the STATUS set, check and encode 18 commands, send) allocates nothing.
TEST(CanDriver, CycleDoesNotAllocate) {
  tk::ShmGuard shm;
  const std::string prefix = Prefix("alloc");
  const can::CanConfig config = can::LoadCanConfig(kConfig);
  emulator::EmulatorOptions o;
  o.user_prefix = prefix;
  emulator::Emulator emu(config, o);
  emu.Start();
  JointLawConfig limits = LimitsFromUrdf(std::string(ALMA_SOURCE_DIR) + "/config/robot/alma_c.urdf", AlmaJointNames(), 2.0);
  CanBackendOptions bo;
  bo.user_prefix = prefix;
  bo.max_missed = 1000;  // a late reply on this busy machine is not what this test is about
  CanBackend backend(config, bo, AlmaJointNames(), limits, nullptr);
  backend.Connect();
  backend.Enable();
  JointLaw law(limits);
  JointTarget target(kN);
  target.SetMode(JointMode::kActive);
  target.kp.setConstant(50.0);
  target.kd.setConstant(1.0);
  Measurement m(kN);
  Eigen::VectorXd tau(kN);
  std::uint16_t faults[kN];
  auto cycle = [&] {
    ASSERT_TRUE(backend.Read(m));
    law.Compute(target, m.q, m.qd, tau, faults);
    backend.WriteTargets(target, m.q, faults);
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  };
  for (int i = 0; i < 50; ++i) cycle();
  alma::testing::StartCountingAllocations();
  for (int i = 0; i < 300; ++i) cycle();
  const std::size_t n = alma::testing::StopCountingAllocations();
  EXPECT_EQ(n, 0u);
  EXPECT_EQ(backend.FaultCode(), 0) << (backend.FaultText() ? backend.FaultText() : "");
  backend.Disable();
  emu.Stop();
}

}  // namespace
}  // namespace alma::joint_driver
