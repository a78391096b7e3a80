#pragma once
/// The WBC component (type `wbc`, thesis sec. 2.4): MpcPlan + RobotState -> WholeBodyController -> JointCommand.
///
/// Topics (defaults): in  /alma/mpc_plan (MpcPlan, plan), /alma/robot_state (RobotState, state);
///                    out /alma/joint_command (JointCommand, command) at rate_hz (default 400 Hz).
/// Parameters: urdf, contact_frames (WBC contacts), foot_frames (bit order of foot_contact), manipulation_frames
/// (the planner's contact points n_mp) and object_dofs (its objects; together they fix the expected nx, nu), rate_hz,
/// plan_timeout_s, plan_max_lead_s, state_timeout_s, use_feedback, mode, WBC task gains, joint_kp/joint_kd of (2.19),
/// damping_kd, max_consecutive_failures, topic names (`alma component types -p`).
/// Clock: MpcPlan.t0_ns is compared with the cycle's steady-clock time (the planner stamps its plans with the same
/// CLOCK_MONOTONIC when both run on one machine).
/// Every cycle: the newest plan is validated once when it arrives (PlanAdapter::Validate), evaluated at the
/// cycle's time (PlanAdapter::Evaluate, feedback u = u_k + K_k (x - x*) when the plan has gains), the WBC runs on
/// the measured q, v (docs/notation.md) and its WbcCommand becomes the joint command of (2.19) (mode active).
/// Damping command (mode damping, tau_ff 0, kp 0, kd = damping_kd, q_des = q, qd_des 0) and a reported fault when
/// there is no RobotState yet, the RobotState is invalid/non-finite/older than state_timeout_s, there is no plan,
/// the plan is invalid or stale, or the WBC rejects its input or has latched its fault (WbcStatus::Fault, after
/// max_consecutive_failures failed solves; HoldingLast keeps the last good command active). A latched WBC fault
/// lasts until the component is deactivated and activated again (WholeBodyController::Reset()).
/// Planner loss (plan_hold_s, docs/deploy.md "Fault handling"): once a plan has been tracked, no new MpcPlan for
/// plan_hold_s (cycle time since the newest plan arrived) ends the hold of the last plan: the WBC stands (joint PD
/// to the joints measured when the stand begins, startup_hold_kp/kd, no feed-forward), fault kPlanLost, until a new
/// valid plan arrives. state_max_age_s > 0 also treats a RobotState stamped longer ago than that as stale (damping):
/// it bounds the reaction to a dead estimator to a few cycles where stamps and the cycle share a clock (clock: sim).
/// Faults never stop the loop (a Step error would stop the damping commands): they are reported through
/// fault() / counters here, on ComponentStatus (error_code kFaultCodeBase + WbcFault, last_error the detail), and
/// one stderr line per change of the fault.
/// Release timing (release_objects, docs/wbc.md "Release timing"): a ball held at start is let go at the control
/// rate at the best instant of the throw within release_window_s before the plan's release (ReleaseTiming); the
/// Grasp command (state RELEASED) goes out on grasp_command_topic on that cycle and again with every new plan.
/// Step() allocates nothing and never throws.
#include "alma/model/model.hpp"
#include "alma/runtime/component.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/subscription.hpp"
#include "alma/wbc/plan_adapter.hpp"
#include "alma/wbc/release_timing.hpp"
#include "alma/wbc/whole_body_controller.hpp"

#include <atomic>
#include <memory>
#include <vector>

namespace alma::wbc {

/// PlanView of a received message (pointers into `plan`).
PlanView ViewOf(const msg::MpcPlan& plan);

enum class WbcFault : int {
  kNone = 0,
  kNoState,        ///< no RobotState received yet
  kInvalidState,   ///< RobotState.valid false or non-finite
  kStaleState,     ///< no new RobotState for state_timeout_s
  kNoPlan,         ///< no MpcPlan received yet
  kInvalidPlan,    ///< dimensions or non-finite values (PlanAdapter::Validate)
  kStalePlan,      ///< beyond the horizon, older than plan_timeout_s, or stamped in the future
  kWbcRejected,    ///< WbcStatus::RejectedInput
  kWbcHolding,     ///< WbcStatus::HoldingLast (command still active)
  kWbcFault,       ///< WbcStatus::Fault (latched)
  kPlanLost,       ///< no new MpcPlan for plan_hold_s after tracking: standing (command active, joint PD)
};
const char* ToString(WbcFault fault);
/// ComponentStatus.error_code of a WBC fault: kFaultCodeBase + WbcFault (0 when none).
inline constexpr int kFaultCodeBase = 900;

class WbcComponent : public runtime::Component {
 public:
  using Component::Component;

  /// Fault of the last cycle and a static text with its detail (thread-safe).
  WbcFault fault() const { return static_cast<WbcFault>(fault_.load(std::memory_order_acquire)); }
  const char* fault_detail() const { return fault_detail_.load(std::memory_order_acquire); }
  uint64_t active_cycles() const { return active_cycles_.load(); }   ///< cycles with an active command
  uint64_t damping_cycles() const { return damping_cycles_.load(); } ///< cycles with the damping command
  uint64_t plans_received() const { return plans_received_.load(); }
  uint64_t stand_cycles() const { return stand_cycles_.load(); }    ///< cycles standing after a lost planner

 protected:
  void DeclareParams(runtime::ParamSchema& schema) override;
  void OnConfigure(const runtime::Params& params) override;
  void OnActivate() override;
  void OnCleanup() override;
  runtime::StepStatus Step(const runtime::StepContext& step) override;

 private:
  void SetFault(WbcFault fault, const char* detail);
  void FillDamping(bool have_q);
  void FillActive();
  /// Before the first active command (estimator converging, no plan yet): joint PD on the first measured joints,
  /// so the robot does not sag under damping while the stack starts; damping afterwards.
  void FillStartupHold();
  /// Planner lost (plan_hold_s): joint PD on the joints measured when the stand began.
  void FillStand();
  void FillJointHold(const Eigen::VectorXd& q_hold);  ///< joint PD to q_hold with the start-up hold gains
  /// Release timing of the held objects on an active cycle; publishes their Grasp commands.
  void UpdateReleases(const runtime::StepContext& step, bool new_plan);

  std::unique_ptr<model::Model> model_;
  std::unique_ptr<WholeBodyController> wbc_;
  std::unique_ptr<PlanAdapter> adapter_;
  WbcReference ref_;
  WbcCommand cmd_;
  Eigen::VectorXd q_, v_;
  double damping_kd_ = 5.0;
  double hold_kp_ = 200.0, hold_kd_ = 4.0;
  bool ever_active_ = false, hold_set_ = false;
  Eigen::VectorXd hold_q_ = Eigen::VectorXd::Zero(msg::NUM_JOINTS);
  uint64_t state_timeout_ns_ = 0;
  uint64_t state_max_age_ns_ = 0;   // 0: off
  uint64_t plan_hold_ns_ = 0;
  uint64_t last_plan_ns_ = 0;       // cycle time at which the newest plan arrived
  bool tracked_ = false, stand_set_ = false;  // a plan has been tracked; stand posture latched
  Eigen::VectorXd stand_q_ = Eigen::VectorXd::Zero(msg::NUM_JOINTS);
  msg::RobotState robot_{};
  msg::MpcPlan plan_{};
  msg::JointCommand out_{};
  uint64_t last_state_count_ = 0, last_state_ns_ = 0, last_plan_count_ = 0, published_ = 0;
  PlanStatus plan_status_ = PlanStatus::NoPlan;
  std::atomic<int> fault_{static_cast<int>(WbcFault::kNoState)};
  std::atomic<const char*> fault_detail_{"no RobotState yet"};
  int reported_fault_ = -1;
  std::atomic<uint64_t> active_cycles_{0}, damping_cycles_{0}, plans_received_{0}, stand_cycles_{0};
  std::unique_ptr<runtime::Subscription<msg::MpcPlan>> plan_sub_;
  std::unique_ptr<runtime::Subscription<msg::RobotState>> state_sub_;
  std::unique_ptr<runtime::Publisher<msg::JointCommand>> cmd_pub_;
  std::vector<ReleaseTiming> releases_;       ///< one per held object (release_objects)
  std::vector<std::string> release_names_;    ///< their names on Grasp
  std::vector<uint8_t> release_sent_;
  msg::Grasp grasp_{};
  uint64_t grasp_seq_ = 0;
  std::unique_ptr<runtime::Publisher<msg::Grasp>> grasp_pub_;
};

}  // namespace alma::wbc
