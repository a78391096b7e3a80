// Kill tests of issue 10 item 6 (docs/deploy.md, "Fault handling"): the stand_still stack in lockstep, one process
// per component group, a component SIGKILLed at a chosen simulator step and restarted later:
//   planner: the WBC tracks the last plan for plan_hold_s, then stands; the base stays up; a restarted planner
//            rejoins the lockstep and the WBC tracks its plans again;
//   wbc:     the joint driver applies damping on the third cycle after the last command's first cycle (watchdog);
//            a restarted WBC commands again and the driver follows;
//   estimator: the WBC sees no fresh RobotState and commands damping: damping applied at the driver within 3
//            cycles of the estimator's first missing step; a restarted estimator brings the stack back.
// Every time is simulated time (steps of 1 ms): the monitor participant pauses the simulation where the test
// kills or restarts a process. Wall-clock timeouts are only guards.
#include "kill_rig.hpp"

#include "alma/joint_driver/joint_driver_component.hpp"
#include "alma/sim/sim_component.hpp"
#include "alma/wbc/wbc_component.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

namespace alma::faults {
namespace {

constexpr std::uint64_t kKillStep = 600;  // 0.6 s: standing, the WBC tracking plans since ~0.05 s
constexpr int kWbcFaultBase = wbc::kFaultCodeBase;

class Kill : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(runtime::testkit::AlmaExecutable())) GTEST_SKIP() << "alma executable not built";
  }
  void TearDown() override {
    if (!rig_) return;
    const std::string dir = rig_->Dir();
    if (HasFailure()) {
      for (const char* p : KillRig::kProcesses) std::fprintf(stderr, "%s", rig_->LogTail(p).c_str());
      std::fprintf(stderr, "run directory: %s\n", dir.c_str());
    }
    rig_.reset();  // stops the processes
    if (!HasFailure()) std::filesystem::remove_all(dir);  // logs are kept for failed runs only
  }
  KillRig& Rig(const std::string& name) {
    RigOptions o;
    o.name = name;
    rig_ = std::make_unique<KillRig>(o);
    options_ = o;
    return *rig_;
  }
  /// Runs the stack to `step` (the monitor holds there) and checks it got there.
  void RunTo(std::uint64_t step) {
    rig_->RunUntil(step);
    ASSERT_TRUE(rig_->WaitHolding(step)) << "the simulation did not reach step " << step << " (newest "
                                         << rig_->Newest() << ")";
  }
  /// Lowest true base height over [from, to].
  double MinBaseZ(std::uint64_t from, std::uint64_t to) {
    double z = 1e9;
    for (std::uint64_t k = from; k <= to; ++k) {
      const StepRecord r = rig_->Record(k);
      if (r.truth) z = std::min(z, r.base_z);
    }
    return z;
  }
  /// Last step <= `before` with a WBC command.
  std::uint64_t LastCommand(std::uint64_t before) {
    for (std::uint64_t k = before; k > 0; --k)
      if (rig_->Record(k).command != CommandKind::kNone) return k;
    return 0;
  }
  /// The stack is running normally at `step`: the WBC tracks, the driver follows (no damping).
  void ExpectTracking(std::uint64_t from, std::uint64_t to) {
    int commands = 0;
    for (std::uint64_t k = from; k <= to; ++k) {
      const StepRecord r = rig_->Record(k);
      if (r.command != CommandKind::kNone) {
        ++commands;
        EXPECT_EQ(r.command, CommandKind::kTrack) << "step " << k << ": " << ToString(r.command);
      }
      EXPECT_FALSE(r.watchdog) << "step " << k;
      EXPECT_FALSE(rig_->DampingAt(k)) << "step " << k;
    }
    EXPECT_GT(commands, 0);
  }
  /// Per-step table (for failures and the log): command, watchdog bit, damping residual, base height.
  void Dump(std::uint64_t from, std::uint64_t to) {
    for (std::uint64_t k = from; k <= to; ++k) {
      const StepRecord r = rig_->Record(k);
      std::printf("  step %llu: command %-7s watchdog %d damping residual %.3g state %d base z %.4f\n",
                  (unsigned long long)k, ToString(r.command), r.watchdog ? 1 : 0, rig_->DampingResidual(k),
                  r.robot_state ? 1 : 0, r.base_z);
    }
  }
  std::unique_ptr<KillRig> rig_;
  RigOptions options_;
};

// The planner dies: hold, stand, base stays up; restarted, it rejoins and the WBC tracks again.
TEST_F(Kill, Planner) {
  KillRig& rig = Rig("planner");
  rig.StartAll();
  RunTo(kKillStep);
  ExpectTracking(kKillStep - 100, kKillStep - 1);
  const double z_before = rig.Record(kKillStep).base_z;
  EXPECT_EQ(rig.Kill("planner"), 128 + SIGKILL);
  const auto plans = rig.PlanSteps();
  ASSERT_FALSE(plans.empty());
  const std::uint64_t last_plan = *std::max_element(plans.begin(), plans.end());
  const std::uint64_t hold = static_cast<std::uint64_t>(std::llround(options_.plan_hold_s / KillRig::kDt));
  std::printf("planner killed at step %llu, last plan t0 step %llu\n", (unsigned long long)kKillStep,
              (unsigned long long)last_plan);

  // 0.7 s without a planner (the sim drops it after drop_timeout_s of wall clock and steps on).
  const std::uint64_t end = kKillStep + 700;
  RunTo(end);
  EXPECT_EQ(rig.PlanSteps().size(), plans.size()) << "no plan after the planner's death";
  EXPECT_TRUE(rig.WaitStatus("sim", sim::kLockstepDropFaultCode, kKillStep)) << "the sim reports the drop";
  // Hold: the last plan is tracked until plan_hold_s after it arrived; then the stand, to the end.
  std::uint64_t first_stand = 0;
  for (std::uint64_t k = last_plan + 1; k <= end; ++k) {
    const CommandKind c = rig.Record(k).command;
    if (c == CommandKind::kNone) continue;
    if (first_stand == 0 && c == CommandKind::kStand) first_stand = k;
    if (first_stand == 0) {
      EXPECT_EQ(c, CommandKind::kTrack) << "step " << k << ": holding the last plan";
    } else {
      EXPECT_EQ(c, CommandKind::kStand) << "step " << k << ": standing";
    }
  }
  std::printf("first stand command at step %llu (last plan + %llu steps; plan_hold_s = %llu steps)\n",
              (unsigned long long)first_stand, (unsigned long long)(first_stand - last_plan),
              (unsigned long long)hold);
  ASSERT_GT(first_stand, 0u) << "the WBC never stood";
  // The WBC counts the hold from the newest plan's arrival (>= its t0; the last plan may also not have reached it).
  std::vector<std::uint64_t> sorted = plans;
  std::sort(sorted.begin(), sorted.end());
  const std::uint64_t previous_plan = sorted.size() > 1 ? sorted[sorted.size() - 2] : sorted.back();
  EXPECT_GT(first_stand, previous_plan + hold) << "stood before plan_hold_s";
  EXPECT_LE(first_stand, last_plan + hold + 50)
      << "the hold is bounded: plan_hold_s after the last plan's arrival (delivery takes wall-clock time while the "
         "simulation runs, up to the reliable repair of a lost fragment)";
  EXPECT_TRUE(rig.WaitStatus("wbc", kWbcFaultBase + static_cast<int>(wbc::WbcFault::kPlanLost), kKillStep));
  for (std::uint64_t k = kKillStep; k < end; ++k) EXPECT_FALSE(rig.Record(k).watchdog) << "step " << k;
  const double z_min = MinBaseZ(kKillStep, end);
  std::printf("base height: %.4f m at the kill, lowest %.4f m over the 0.7 s without planner\n", z_before, z_min);
  EXPECT_GT(z_min, z_before - 0.05) << "the robot stands";
  EXPECT_GT(z_min, 0.3);

  // Restart: the new planner rejoins the lockstep (the sim waits for it again) and plans; the WBC tracks again.
  rig.Start("planner");
  ASSERT_TRUE(rig.WaitAnswered("planner", end)) << "the restarted planner answers the held step";
  const std::uint64_t back = rig.RunPacedUntil(end, 300, [&] { return rig.PlanSteps().size() > plans.size(); });
  std::printf("restarted planner: first plan by step %llu (%llu steps after the restart)\n",
              (unsigned long long)back, (unsigned long long)(back - end));
  ASSERT_GT(back, 0u) << "no plan from the restarted planner";
  const std::uint64_t resume_end = back + 300;
  ASSERT_TRUE(rig.RunRealTime(back, back + 100));  // the restarted process warms up (Kill.Wbc)
  RunTo(resume_end);
  EXPECT_TRUE(rig.WaitStatus("sim", 0, end)) << "the drop is cleared";
  const auto after = rig.PlanSteps();
  ASSERT_GT(after.size(), plans.size()) << "the restarted planner publishes plans";
  const std::uint64_t new_plan = after[plans.size()];
  EXPECT_GE(new_plan, end);
  // The restarted planner answers every step it is due (the sim waited for it again).
  EXPECT_TRUE(rig.WaitAnswered("planner", resume_end - 1, std::chrono::seconds(5)));
  // The WBC tracks again once it has matched the new process's plan writer (discovery of a restarted participant
  // takes wall-clock time: once 30 ms after the rig's own reader had the first plan, at about real time), and from
  // then on without a break.
  std::uint64_t tracking = 0;
  for (std::uint64_t k = new_plan; k < resume_end && tracking == 0; ++k)
    if (rig.Record(k).command == CommandKind::kTrack) tracking = k;
  std::printf("the WBC tracks again from step %llu (first new plan at step %llu)\n", (unsigned long long)tracking,
              (unsigned long long)new_plan);
  ASSERT_GT(tracking, 0u) << "the WBC never tracked the restarted planner's plans";
  EXPECT_LE(tracking, new_plan + 100) << "the WBC takes up the new plans within 100 steps (0.1 s at real time)";
  ExpectTracking(tracking, resume_end - 1);
  EXPECT_TRUE(rig.WaitStatus("wbc", 0, end)) << "the WBC fault cleared";
  EXPECT_GT(MinBaseZ(end, resume_end), 0.3);
}

// The WBC dies: the driver's watchdog damps on the third cycle without a fresh command; a restarted WBC commands
// again and the driver follows.
TEST_F(Kill, Wbc) {
  KillRig& rig = Rig("wbc");
  rig.StartAll();
  RunTo(kKillStep);
  ExpectTracking(kKillStep - 100, kKillStep - 1);
  EXPECT_EQ(rig.Kill("wbc"), 128 + SIGKILL);
  const std::uint64_t end = kKillStep + 100;
  RunTo(end);
  const std::uint64_t c = LastCommand(end);
  const std::uint64_t first_applied = c + 1;  // a command stamped k reaches the driver's step k + 1
  std::uint64_t first_damping = 0;
  for (std::uint64_t k = first_applied; k < end && first_damping == 0; ++k)
    if (rig.DampingAt(k)) first_damping = k;
  std::printf("wbc killed at step %llu: last command stamped %llu, first damping step %llu (%lld cycles after "
              "the command's first cycle)\n", (unsigned long long)kKillStep, (unsigned long long)c,
              (unsigned long long)first_damping, (long long)first_damping - (long long)first_applied);
  Dump(c - 2, c + 8);
  ASSERT_GT(first_damping, 0u) << "the driver never damped";
  EXPECT_LE(first_damping, first_applied + options_.command_timeout_cycles) << "damping within 3 cycles";
  for (std::uint64_t k = first_applied; k < first_damping; ++k) {
    EXPECT_FALSE(rig.Record(k).watchdog) << "step " << k << ": the last command is followed until the watchdog";
  }
  for (std::uint64_t k = first_damping; k < end - 1; ++k) {
    EXPECT_TRUE(rig.DampingAt(k)) << "step " << k << ": residual " << rig.DampingResidual(k);
    EXPECT_TRUE(rig.Record(k).watchdog) << "step " << k << ": reported in JointState.fault";
  }
  EXPECT_TRUE(rig.WaitStatus("joint_driver", joint_driver::kCommandTimeoutFaultCode, kKillStep));
  EXPECT_TRUE(rig.WaitStatus("sim", sim::kLockstepDropFaultCode, kKillStep));

  // Restart: commands flow again, the driver leaves damping.
  rig.Start("wbc");
  ASSERT_TRUE(rig.WaitAnswered("wbc", end)) << "the restarted WBC answers the held step";
  // Its first commands may be damping (no RobotState matched yet), then the start-up hold (no plan matched yet),
  // then tracking: paced until it tracks (its inputs matched by DDS discovery).
  const std::uint64_t tracking_at = rig.RunPacedUntil(end, 300, [&] {
    const std::uint64_t k = rig.Newest();
    return k > end + 1 && rig.Record(k - 1).command == CommandKind::kTrack;
  });
  ASSERT_GT(tracking_at, 0u) << "the restarted WBC never tracks";
  std::uint64_t first_new = 0, first_active = 0;
  for (std::uint64_t k = end; k < tracking_at && first_new == 0; ++k)
    if (rig.Record(k).command != CommandKind::kNone) first_new = k;
  for (std::uint64_t k = first_new + 1; k <= tracking_at && first_active == 0; ++k)
    if (!rig.DampingAt(k)) first_active = k;
  std::printf("restarted wbc: first command stamped %llu, the driver leaves damping at step %llu, tracking at %llu\n",
              (unsigned long long)first_new, (unsigned long long)first_active, (unsigned long long)tracking_at);
  ASSERT_GT(first_new, 0u) << "no command from the restarted WBC";
  ASSERT_GT(first_active, 0u) << "the driver stays in damping";
  const std::uint64_t resume_end = tracking_at + 300;
  // The restarted process is still warming up: 100 steps at about real time before the rig runs ahead of the wall
  // clock again (in CI a free run right after the restart let the asynchronous estimator fall 2.5 ms behind, the
  // WBC's state_max_age_s, about once in 7 runs; the WBC then damped, as it should for a stale state).
  ASSERT_TRUE(rig.RunRealTime(tracking_at, tracking_at + 100));
  RunTo(resume_end);
  for (std::uint64_t k = first_new + 1; k < resume_end - 1; ++k) {
    EXPECT_FALSE(rig.Record(k).watchdog) << "step " << k << ": commands flow, the watchdog is off";
    if (k >= first_active) {
      EXPECT_FALSE(rig.DampingAt(k)) << "step " << k;
    }
  }
  EXPECT_TRUE(rig.WaitStatus("joint_driver", 0, end));
  EXPECT_TRUE(rig.WaitStatus("sim", 0, end));
  ExpectTracking(tracking_at + 10, resume_end - 1);
  std::printf("base height lowest %.4f m (kill to restart + 0.3 s)\n", MinBaseZ(kKillStep, resume_end));
  EXPECT_GT(MinBaseZ(kKillStep, resume_end), 0.3);
}

// The estimator dies: no fresh RobotState, the WBC commands damping; applied within 3 cycles of the estimator's
// first missing step. A restarted estimator brings the stack back.
TEST_F(Kill, Estimator) {
  KillRig& rig = Rig("estimator");
  rig.StartAll();
  RunTo(kKillStep);
  ExpectTracking(kKillStep - 100, kKillStep - 1);
  EXPECT_EQ(rig.Kill("estimator"), 128 + SIGKILL);
  const std::uint64_t end = kKillStep + 100;
  RunTo(end);
  const std::uint64_t last_state = rig.LastRobotStateStep();
  const std::uint64_t missing = last_state + 1;  // the estimator's first step without output
  std::uint64_t first_damping = 0;
  for (std::uint64_t k = missing; k < end && first_damping == 0; ++k)
    if (rig.DampingAt(k)) first_damping = k;
  std::printf("estimator killed at step %llu: last RobotState %llu, first damping step %llu (%lld cycles after "
              "the first missing state)\n", (unsigned long long)kKillStep, (unsigned long long)last_state,
              (unsigned long long)first_damping, (long long)first_damping - (long long)missing);
  Dump(last_state - 2, last_state + 8);
  ASSERT_GT(first_damping, 0u) << "the driver never damped";
  EXPECT_LE(first_damping, missing + 3) << "damping within 3 cycles of the estimator's death";
  for (std::uint64_t k = first_damping; k < end - 1; ++k)
    EXPECT_TRUE(rig.DampingAt(k)) << "step " << k << ": residual " << rig.DampingResidual(k);
  for (std::uint64_t k = first_damping + 2; k < end; ++k) {
    const CommandKind c = rig.Record(k).command;
    if (c != CommandKind::kNone) {
      EXPECT_EQ(c, CommandKind::kDamping) << "step " << k;
    }
  }
  EXPECT_TRUE(rig.WaitStatus("wbc", kWbcFaultBase + static_cast<int>(wbc::WbcFault::kStaleState), kKillStep));
  EXPECT_TRUE(rig.WaitStatus("sim", sim::kLockstepDropFaultCode, kKillStep));

  // Restart: states flow again, the WBC tracks, the driver leaves damping.
  rig.Start("estimator");
  ASSERT_TRUE(rig.WaitAnswered("estimator", end)) << "the restarted estimator answers the held step";
  // The WBC hears the new estimator (converging first: damping), then tracks again.
  const std::uint64_t back = rig.RunPacedUntil(end, 300, [&] {
    const std::uint64_t k = rig.Newest();
    return k > end + 1 && rig.Record(k - 1).command == CommandKind::kTrack;
  });
  std::printf("restarted estimator: the WBC tracks again at step %llu (%llu steps after the restart)\n",
              (unsigned long long)back, (unsigned long long)(back - end));
  ASSERT_GT(back, 0u) << "the WBC never tracks again";
  const std::uint64_t resume_end = back + 300;
  ASSERT_TRUE(rig.RunRealTime(back, back + 100));  // the restarted process warms up (Kill.Wbc)
  RunTo(resume_end);
  EXPECT_GT(rig.LastRobotStateStep(), end);
  EXPECT_TRUE(rig.WaitStatus("sim", 0, end));
  EXPECT_TRUE(rig.WaitStatus("wbc", 0, end));
  ExpectTracking(back, resume_end - 1);
  std::printf("base height lowest %.4f m (kill to restart + 0.3 s)\n", MinBaseZ(kKillStep, resume_end));
  EXPECT_GT(MinBaseZ(kKillStep, resume_end), 0.3);
}

}  // namespace
}  // namespace alma::faults
