#pragma once
/// The estimator component (type `estimator`): RobotState and ObjectState from Imu and JointState.
///
/// Topics (defaults): in  /alma/imu (Imu, sensor), /alma/joint_state (JointState, sensor);
///                    out /alma/robot_state (RobotState, state; valid = true after convergence),
///                        /alma/object_state (ObjectState, state; estimated = true; with door.enabled or world:
///                        one entry per estimated door, id = the door's index in the world file's objects).
/// With use_ground_truth: /alma/sim/truth/robot and /alma/sim/truth/objects are republished unchanged on the
/// output topics instead (A/B comparison against the estimate). See docs/estimator.md.
#include "alma/estimator/multi_object_estimator.hpp"
#include "alma/estimator/state_estimator.hpp"
#include "alma/runtime/component.hpp"
#include "alma/runtime/messages.hpp"
#include "alma/runtime/publisher.hpp"
#include "alma/runtime/subscription.hpp"

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace alma::estimator {

class EstimatorComponent : public runtime::Component {
 public:
  using Component::Component;

  /// Default URDF (config/robot/alma_c.urdf of the source tree).
  static std::string DefaultUrdf();

 protected:
  void DeclareParams(runtime::ParamSchema& schema) override;
  void OnConfigure(const runtime::Params& params) override;
  void OnCleanup() override;
  runtime::StepStatus Step(const runtime::StepContext& step) override;

 private:
  runtime::StepStatus StepTruth(const runtime::StepContext& step);
  void FillRobotState(const msg::JointState& joints, uint64_t stamp_ns);
  void FillObjectState(uint64_t stamp_ns);

  bool use_ground_truth_ = false;
  int max_rejected_ = 100;
  std::array<bool, kNumFeet> schedule_{{true, true, true, true}};
  std::unique_ptr<StateEstimator> estimator_;
  std::unique_ptr<MultiObjectEstimator> doors_;  ///< null: no door estimate
  std::vector<uint32_t> door_ids_;              ///< ObjectEntry.id per door (world: index in the file's objects)
  std::vector<std::string> door_names_;
  int ee_entry_ = -1, elbow_entry_ = -1;  ///< manipulation entries in RobotState's ARM_EE / ARM_ELBOW slots
  double door_sign_ = -1.0;  ///< -1: truth doors in the simulator's convention (theta_sim = -theta_planner)
  std::unique_ptr<runtime::Subscription<msg::Imu>> imu_sub_;
  std::unique_ptr<runtime::Subscription<msg::JointState>> joint_sub_;
  std::unique_ptr<runtime::Subscription<msg::RobotState>> truth_robot_sub_;
  std::unique_ptr<runtime::Subscription<msg::ObjectState>> truth_objects_sub_;
  std::unique_ptr<runtime::Publisher<msg::RobotState>> robot_pub_;
  std::unique_ptr<runtime::Publisher<msg::ObjectState>> object_pub_;
  msg::Imu imu_{};
  msg::JointState joints_{};
  msg::RobotState robot_{};
  msg::ObjectState objects_{};
  ImuSample imu_sample_;
  JointSample joint_sample_;
  uint64_t last_imu_seq_ = ~0ull, last_imu_stamp_ = ~0ull;
  uint64_t last_truth_seq_ = ~0ull, last_truth_objects_seq_ = ~0ull;
  uint64_t seq_ = 0, object_seq_ = 0;
  int rejected_in_a_row_ = 0;
};

}  // namespace alma::estimator
