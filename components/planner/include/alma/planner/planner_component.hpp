#pragma once
/// The planner component: MpcPlan from RobotState, ObjectState, TaskReference and GaitCommand (thesis 2.4).
///
/// Topics (defaults): in  /alma/robot_state (RobotState, state), /alma/object_state (ObjectState, state),
///                        /alma/task_reference (TaskReference, plan), /alma/gait_command (GaitCommand, plan);
///                    out /alma/mpc_plan (MpcPlan, plan) at the scenario's mpc_rate (>= 60 Hz by default),
///                        /alma/grasp_command (Grasp, status): for each ball held at start (attached_to), the
///                        release once a plan lets go of it (PlanReleasesObject), repeated at every update after.
/// Parameters: scenario (name or file, required), set (list of key=value overrides), threads, topic names,
/// use_sim_time (plan times follow /alma/sim/clock instead of the steady clock; no plan before the first tick).
/// A failed or non-finite solve republishes the last good plan with its solver_status set to the failure.
#include "alma/planner/mpc.hpp"
#include "alma/planner/scenario.hpp"
#include "alma/runtime/component.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/subscription.hpp"

#include <memory>

namespace alma::planner {

class PlannerComponent : public runtime::Component {
 public:
  using Component::Component;

 protected:
  void DeclareParams(runtime::ParamSchema& schema) override;
  void OnConfigure(const runtime::Params& params) override;
  void OnCleanup() override;
  runtime::StepStatus Step(const runtime::StepContext& step) override;

 private:
  void FillPlan(uint64_t now_ns, uint64_t seq, bool ok);

  Scenario scenario_;
  std::shared_ptr<ContactImplicitProblem> problem_;
  std::unique_ptr<Mpc> mpc_;
  std::unique_ptr<runtime::Subscription<msg::RobotState>> robot_state_;
  std::unique_ptr<runtime::Subscription<msg::ObjectState>> object_state_;
  std::unique_ptr<runtime::Subscription<msg::TaskReference>> task_reference_;
  std::unique_ptr<runtime::Subscription<msg::GaitCommand>> gait_command_;
  std::unique_ptr<runtime::Subscription<msg::SimClock>> sim_clock_;  ///< only with use_sim_time
  std::unique_ptr<runtime::Publisher<msg::MpcPlan>> plan_pub_;
  std::unique_ptr<runtime::Publisher<msg::Grasp>> grasp_pub_;
  msg::Grasp grasp_{};
  std::vector<char> release_sent_;  ///< per object: the release decided (held objects only)
  std::vector<char> object_seen_;   ///< per object: an ObjectState entry arrived (else: a held ball is at its frame)
  double release_force_ = 1.0;
  uint64_t grasp_seq_ = 0;
  msg::RobotState robot_{};
  msg::ObjectState objects_msg_{};
  msg::TaskReference task_{};
  msg::GaitCommand gait_{};
  msg::MpcPlan plan_{};
  msg::SimClock clock_{};
  std::vector<Eigen::VectorXd> object_q_, object_v_;
  uint64_t start_ns_ = 0;
  bool started_ = false;
  bool verbose_ = false;  ///< print every update (parameter verbose)
  uint64_t last_task_seq_ = ~0ull, last_gait_seq_ = ~0ull;
};

}  // namespace alma::planner
