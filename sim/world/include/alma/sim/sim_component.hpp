#pragma once
// The simulator component: owns a World (world YAML) and steps it at 1 kHz, in real time (paced by the wall
// clock) or in lockstep (one step only when every participant due at that step has answered; docs/sim.md).
//
// Outputs: /alma/sim/clock (SimClock, every step), /alma/sim/truth/robot (RobotState, ground truth),
// /alma/sim/truth/objects (ObjectState, estimated = false), and to the joint driver's sim backend
// /alma/sim/imu (Imu) and /alma/sim/joint_encoders (JointState, header.seq = step).
// Grasps (docs/sim.md, "Grasp"): in /alma/grasp_command (Grasp, state RELEASED: drop the object held by a robot
// frame before the next step), out /alma/sim/truth/grasp (Grasp: each held object at the start, each release when
// it happens). A command naming an unknown or never-held object is reported (stderr, ComponentStatus 702), ignored.
// Inputs: /alma/sim/motor_torque (JointCommand from the joint driver, tau_ff = motor torque, header.seq = step
// answered), /alma/sim/lockstep_ack (SimClock with header.frame_id = participant name, step = step answered).
// Lockstep fault handling (docs/deploy.md, "Fault handling"): with lockstep_drop_timeout_s > 0 a participant that has
// answered before and then leaves a due step unanswered for that long (wall clock) is dropped: the sim steps without
// it until it answers again (a restarted process rejoins with its first answer). Reported on ComponentStatus.
#include "alma/runtime/component.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/subscription.hpp"
#include "alma/sim/world.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace alma::sim {

/// ComponentStatus.error_code while a lockstep participant is dropped (last_error names it).
inline constexpr int kLockstepDropFaultCode = 701;
/// ComponentStatus.error_code after a grasp command the world rejected (last_error says which and why).
inline constexpr int kGraspCommandFaultCode = 702;

class SimComponent : public runtime::Component {
 public:
  explicit SimComponent(const runtime::ComponentContext& context) : Component(context) {}
  ~SimComponent() override;

  /// Steps taken since activation.
  std::uint64_t Steps() const { return steps_.load(); }
  /// True once duration_s of simulated time has passed (the world stops stepping).
  bool Finished() const { return finished_.load(); }
  /// Joint positions of every step (n_j per step, appended after each step) when record_trajectory is on.
  /// Read only after Finished() or deactivation.
  const std::vector<double>& Trajectory() const { return trajectory_; }
  /// Lockstep participants currently dropped (not waited for) and drop / rejoin events since configure.
  int DroppedParticipants();
  std::uint64_t Drops() const { return drops_.load(); }
  std::uint64_t Rejoins() const { return rejoins_.load(); }
  /// Measured real-time factor over the run so far.
  double RealTimeFactor() const { return rtf_.load(); }
  World* GetWorld() { return world_.get(); }

 protected:
  void DeclareParams(runtime::ParamSchema& s) override;
  void OnConfigure(const runtime::Params& p) override;
  void OnActivate() override;
  void OnDeactivate() override;
  void OnCleanup() override;

 private:
  struct Participant {
    std::string name;
    std::uint64_t period = 1;
    std::uint64_t answered = 0;  // highest step answered + 1
    bool keep = false;           // never dropped (lockstep_keep)
    bool dropped = false;        // not waited for until it answers again
    bool rejoined = false;       // answered while dropped: reported by the stepping thread
    std::string drop_text;       // ComponentStatus text while dropped (built at configure)
  };
  void Run();
  void Publish();       ///< truth and sensors of the current step (and the clock in real-time mode)
  void PublishClock();  ///< SimClock of the current step
  bool WaitForAnswers(std::uint64_t step);
  /// Drops the participants due at `step` that have not answered (lockstep_drop_timeout_s); mutex_ held.
  void DropOverdue(std::uint64_t step, double waited_s);
  /// Reports rejoins and the current drop state on ComponentStatus; mutex_ held.
  void ReportParticipants(std::uint64_t step);
  void OnTorque(const msg::JointCommand& m);
  void OnAck(const msg::SimClock& m);
  void OnGraspCommand(const msg::Grasp& m);
  /// Applies the grasp commands received since the last step (stepping thread; no allocation).
  void ApplyGraspCommands();
  void PublishGrasp(int object, bool held);

  std::unique_ptr<World> world_;
  bool lockstep_ = false, wait_driver_ = true, record_ = false;
  double rtf_target_ = 1.0, duration_s_ = 0.0, lockstep_timeout_s_ = 1.0, drop_timeout_s_ = 0.0;
  int truth_every_ = 1;
  std::vector<Participant> participants_;
  std::vector<std::pair<int, int>> contact_slots_;  // (RobotState contact slot, World contact frame)
  std::unique_ptr<runtime::Publisher<msg::SimClock>> clock_pub_;
  std::unique_ptr<runtime::Publisher<msg::RobotState>> truth_robot_pub_;
  std::unique_ptr<runtime::Publisher<msg::ObjectState>> truth_objects_pub_;
  std::unique_ptr<runtime::Publisher<msg::JointState>> enc_pub_;
  std::unique_ptr<runtime::Publisher<msg::Imu>> imu_pub_;
  std::unique_ptr<runtime::Subscription<msg::JointCommand>> torque_sub_;
  std::unique_ptr<runtime::Subscription<msg::SimClock>> ack_sub_;
  std::unique_ptr<runtime::Subscription<msg::Grasp>> grasp_sub_;
  std::unique_ptr<runtime::Publisher<msg::Grasp>> grasp_pub_;
  static constexpr int kMaxPendingGrasps = 16;
  struct PendingGrasp {
    std::uint32_t object_id = 0;
    char name[24] = {};
    std::uint8_t state = 0;
  };
  PendingGrasp pending_grasps_[kMaxPendingGrasps];  // guarded by mutex_
  int num_pending_grasps_ = 0;                       // guarded by mutex_
  PendingGrasp applying_[kMaxPendingGrasps];         // stepping thread
  msg::Grasp grasp_msg_{};
  std::uint64_t grasp_seq_ = 0;
  char grasp_error_[160] = {};                       // ComponentStatus text of the last rejected command
  char last_error_printed_[160] = {};
  // Shared with the DDS callbacks.
  std::mutex mutex_;
  std::condition_variable answered_cv_;
  std::uint64_t driver_answered_ = 0;  // highest step answered by the driver + 1
  std::uint64_t wait_step_ = ~0ull;    // the step being waited for, since wait_start_ (drop timer)
  std::chrono::steady_clock::time_point wait_start_{};
  Eigen::VectorXd tau_in_;             // torques of the newest answer (n_j)
  // Owned by the stepping thread.
  Eigen::VectorXd tau_step_, q_, v_;
  msg::SimClock clock_{};
  msg::RobotState truth_robot_{};
  msg::ObjectState truth_objects_{};
  msg::JointState enc_{};
  msg::Imu imu_{};
  std::vector<double> trajectory_;
  std::thread thread_;
  std::atomic<bool> stop_{false}, finished_{false};
  std::atomic<std::uint64_t> steps_{0}, drops_{0}, rejoins_{0};
  int reported_drop_ = -1;  // participant whose drop is reported (-1: none)
  std::atomic<double> rtf_{0.0};
};

}  // namespace alma::sim
