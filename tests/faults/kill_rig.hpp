#pragma once
// Test rig of the kill tests (docs/deploy.md, "Fault handling"): the stand_still scenario's world and components,
// one process per component group (sim + joint_driver | estimator | planner | wbc), each `clock: sim` process a
// lockstep participant, started with `alma launch FILE --process NAME`. The test process is a lockstep participant
// too ("monitor", in lockstep_keep): it records every simulator step (truth, the driver's JointState, commands,
// plans, states, acks, ComponentStatus) and answers a step only after it has seen that step's data and the test
// lets it (RunUntil), so the test decides at which simulated step a component is killed or restarted, without
// depending on wall-clock races.
#include "alma/joint_driver/joint_law.hpp"
#include "alma/runtime/host.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/participant.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/subscription.hpp"
#include "alma/runtime/testing.hpp"

#include <yaml-cpp/yaml.h>

#include <array>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <ostream>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace alma::faults {

/// What the WBC commanded in one cycle.
enum class CommandKind { kNone, kTrack, kStand, kDamping, kOther };
const char* ToString(CommandKind kind);
std::ostream& operator<<(std::ostream& os, CommandKind kind);

/// One simulator step as the monitor saw it.
struct StepRecord {
  bool truth = false;                  ///< /alma/sim/truth/robot of this step arrived
  double base_z = 0.0;                 ///< true base height
  std::array<double, 18> tau{};        ///< torques applied during the previous step (the driver's answer to it)
  bool joint_state = false;            ///< the driver's JointState of this step arrived
  std::array<double, 18> qd{};         ///< measured joint velocities the driver's law used
  bool watchdog = false;               ///< kFaultCommandTimeout on every joint
  CommandKind command = CommandKind::kNone;  ///< the WBC's command stamped with this step
  bool robot_state = false;            ///< a RobotState stamped with this step arrived
};

struct StatusEvent {
  std::uint64_t step;  ///< newest simulator step when it arrived
  int code;
  std::string text;
};

struct RigOptions {
  std::string name;                    ///< test name (directory, log files)
  double plan_hold_s = 0.2;            ///< WBC plan hold
  double state_max_age_s = 0.0025;     ///< WBC: RobotState older than this -> damping (above the 2 ms of
                                       ///< cross-process delivery jitter seen in normal lockstep operation)
  double wbc_rate_hz = 1000.0;         ///< WBC at the driver rate: a dead estimator is seen one cycle earlier
  int command_timeout_cycles = 3;      ///< joint driver watchdog
  double drop_timeout_s = 1.0;         ///< sim: drop a silent participant after this (wall clock)
  bool shared_memory = false;          ///< DDS shared-memory transport (docs/deploy.md: off where processes restart)
};

class KillRig {
 public:
  static constexpr double kDt = 0.001;  ///< world step (the generated world's dt)
  static constexpr const char* kProcesses[] = {"sim", "estimator", "planner", "wbc"};

  explicit KillRig(const RigOptions& options);
  ~KillRig();  ///< stops the monitor and every process (SIGTERM)

  /// Starts every process (estimator, planner, wbc, then sim).
  void StartAll();
  void Start(const std::string& process);
  /// SIGKILL and wait for the exit; returns the exit status (137 = killed).
  int Kill(const std::string& process);

  /// Lets the monitor answer every step below `step`; it holds (the simulation pauses) at `step`.
  void RunUntil(std::uint64_t step);
  /// After a restart: advances one step at a time, giving DDS discovery wall-clock time per step (10 ms for the
  /// first 20 steps, then 100 ms: a restarted participant can need a discovery announcement period, seconds, before
  /// every peer has matched it), until `recovered()` holds or `max_steps` have passed. Returns the step at which it
  /// held (0: never).
  std::uint64_t RunPacedUntil(std::uint64_t from, std::uint64_t max_steps, const std::function<bool()>& recovered);
  /// Steps from `from` to `to` one step at a time, at about real time (1 ms per step): a restarted process warms
  /// up (discovery, first allocations, page faults) while the asynchronous estimator keeps up, as it does on the
  /// robot, where the plant does not run ahead of the wall clock. False if a step is not reached.
  bool RunRealTime(std::uint64_t from, std::uint64_t to);
  /// Waits until the monitor holds at `step` (every earlier step answered and recorded).
  bool WaitHolding(std::uint64_t step, std::chrono::milliseconds timeout = std::chrono::seconds(60));
  /// Waits until `process` has answered a lockstep step >= `step`.
  bool WaitAnswered(const std::string& process, std::uint64_t step,
                    std::chrono::milliseconds timeout = std::chrono::seconds(60));
  /// Waits until `component` has reported error_code == code on ComponentStatus (since `since_step`).
  bool WaitStatus(const std::string& component, int code, std::uint64_t since_step,
                  std::chrono::milliseconds timeout = std::chrono::seconds(20));

  // Recorded data (copies, thread-safe).
  StepRecord Record(std::uint64_t step) const;
  std::vector<std::uint64_t> PlanSteps() const;  ///< t0 of every plan received, in simulator steps
  std::uint64_t LastRobotStateStep() const;
  std::vector<StatusEvent> StatusEvents(const std::string& component) const;
  std::uint64_t Newest() const;  ///< newest simulator step seen

  /// The driver applied damping at `step`: the torques applied during step -> step+1 are the driver's damping law
  /// (-kd_damping qd(step), then its velocity and torque limits: JointLaw with the driver's URDF limits).
  /// Needs the truth of step+1 and the JointState of step; false if either is missing.
  bool DampingAt(std::uint64_t step) const;
  /// Largest |tau - damping law(qd)| over the joints at `step` (NaN when data is missing).
  double DampingResidual(std::uint64_t step) const;

  const std::string& Dir() const { return dir_; }
  std::string LogTail(const std::string& process, int lines = 30) const;
  double kd_damping() const { return kd_damping_; }
  double hold_kp() const { return hold_kp_; }

 private:
  void WriteFiles();
  void AckLoop();
  StepRecord& At(std::uint64_t step);  // mutex_ held
  std::uint64_t StepOf(std::uint64_t stamp_ns) const;

  RigOptions options_;
  std::string dir_, launch_file_;
  double kd_damping_ = 2.0, hold_kp_ = 200.0;
  std::unique_ptr<joint_driver::JointLaw> law_;  // the driver's law and limits (damping reference)
  runtime::testkit::ShmGuard shm_;
  std::map<std::string, std::unique_ptr<runtime::testkit::ChildProcess>> children_;
  std::map<std::string, int> starts_;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<StepRecord> steps_;
  std::vector<std::uint64_t> plans_;
  std::uint64_t last_robot_state_ = 0;
  std::map<std::string, std::uint64_t> answered_;  // process -> highest step answered + 1
  std::map<std::string, std::vector<StatusEvent>> status_;
  std::map<std::string, int> last_code_;
  std::uint64_t newest_ = 0, ticks_ = 0, run_until_ = 0, holding_ = ~0ull;
  bool stop_ = false;

  std::unique_ptr<runtime::Participant> participant_;
  std::unique_ptr<runtime::Publisher<msg::SimClock>> ack_;
  std::unique_ptr<runtime::Subscription<msg::SimClock>> clock_sub_, ack_sub_;
  std::unique_ptr<runtime::Subscription<msg::RobotState>> truth_sub_, state_sub_;
  std::unique_ptr<runtime::Subscription<msg::JointState>> joint_sub_;
  std::unique_ptr<runtime::Subscription<msg::JointCommand>> command_sub_;
  std::unique_ptr<runtime::Subscription<msg::MpcPlan>> plan_sub_;
  std::unique_ptr<runtime::Subscription<msg::ComponentStatus>> status_sub_;
  std::thread ack_thread_;
};

}  // namespace alma::faults
