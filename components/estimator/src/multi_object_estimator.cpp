// MultiObjectEstimator: which manipulation frame acts on which object, then the open-loop object steps (3.5).
#include "alma/estimator/multi_object_estimator.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace alma::estimator {

MultiObjectEstimator::MultiObjectEstimator(const std::vector<FrameGate>& frames) {
  if (frames.size() > static_cast<std::size_t>(kMaxManipulationFrames)) {
    throw std::invalid_argument("MultiObjectEstimator: at most " + std::to_string(kMaxManipulationFrames) +
                                " frames, got " + std::to_string(frames.size()));
  }
  frame_count_ = static_cast<int>(frames.size());
  for (int k = 0; k < frame_count_; ++k) {
    if (!std::isfinite(frames[k].max_gap) || frames[k].max_gap < 0.0) {
      throw std::invalid_argument("MultiObjectEstimator: frame " + std::to_string(k) +
                                  ": contact gate must be a finite number >= 0");
    }
    frames_[k] = frames[k];
  }
  objects_.reserve(kMaxObjects);
  for (auto& c : contacts_) {
    c.position.setZero();
    c.velocity.setZero();
    c.force.setZero();
  }
}

void MultiObjectEstimator::AddObject(std::unique_ptr<ObjectEstimator> object) {
  if (!object) throw std::invalid_argument("MultiObjectEstimator: null object");
  if (Count() >= kMaxObjects) {
    throw std::invalid_argument("MultiObjectEstimator: at most " + std::to_string(kMaxObjects) + " objects");
  }
  objects_.push_back(std::move(object));
}

EstimatorStatus MultiObjectEstimator::Step(const ManipulationContact* frames, int count, double dt) {
  if (count != frame_count_ || (count > 0 && frames == nullptr)) return EstimatorStatus::kBadInput;
  // Arm attribution: the arm frame nearest the object whose gate it passes (first frame on a tie).
  int arm_frame = -1, arm_object = -1;
  double arm_gap = std::numeric_limits<double>::infinity();
  for (int k = 0; k < count; ++k) {
    if (frames_[k].kind != ManipulationFrameKind::kArm) continue;
    planner::ContactKinematics& c = contacts_[0];
    c.position = frames[k].position;
    c.velocity = frames[k].velocity;
    c.force = frames[k].force;
    for (int i = 0; i < Count(); ++i) {
      const double gap = objects_[i]->ContactGap(c);
      if (gap <= frames_[k].max_gap && gap < arm_gap) {
        arm_gap = gap;
        arm_frame = k;
        arm_object = i;
      }
    }
  }
  EstimatorStatus result = EstimatorStatus::kOk;
  for (int i = 0; i < Count(); ++i) {
    int n = 0;
    for (int k = 0; k < count; ++k) {
      if (!frames[k].contact) continue;
      const bool arm = frames_[k].kind == ManipulationFrameKind::kArm;
      if (arm && (k != arm_frame || i != arm_object)) continue;
      contacts_[n].position = frames[k].position;
      contacts_[n].velocity = frames[k].velocity;
      contacts_[n].force = frames[k].force;  // on the robot, as the object models expect (Q = -J_o^T f, (2.18))
      equations_[n] = frames[k].force_equation;
      gaps_[n] = frames_[k].max_gap;
      frame_of_[n] = k;
      ++n;
    }
    const EstimatorStatus status = objects_[i]->Step(contacts_.data(), n, dt, gaps_.data(), equations_.data());
    if (status != EstimatorStatus::kOk) {
      if (result == EstimatorStatus::kOk) result = status;
      continue;
    }
    acting_[i] = 0;
    for (int c = 0; c < n; ++c) {
      if (objects_[i]->ContactActed(c)) acting_[i] |= 1u << frame_of_[c];
    }
  }
  return result;
}

}  // namespace alma::estimator
