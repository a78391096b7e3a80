// MultiObjectEstimator: which manipulation frame acts on which object, then the open-loop object steps (3.5).
#include "alma/estimator/multi_object_estimator.hpp"

#include <algorithm>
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
    if (!std::isfinite(frames[k].radius)) {
      throw std::invalid_argument("MultiObjectEstimator: frame " + std::to_string(k) + ": radius must be finite");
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
  // Arm frames: each on the object nearest to it whose gate it passes.
  int in_gate = 0, nearest = -1;
  bool shareable = true, any_contact = false;
  double nearest_gap = std::numeric_limits<double>::infinity();
  planner::ContactKinematics& probe = contacts_[0];
  for (int k = 0; k < count; ++k) {
    arm_object_[k] = -1;
    arm_force_[k] = frames[k].force;
    arm_equation_[k] = frames[k].force_equation;
    if (frames_[k].kind != ManipulationFrameKind::kArm) continue;
    probe.position = frames[k].position;
    probe.velocity = frames[k].velocity;
    probe.force = frames[k].force;
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < Count(); ++i) {
      const double gap = objects_[i]->ContactGap(probe);
      if (gap <= frames_[k].max_gap && gap < best) {
        best = gap;
        arm_object_[k] = i;
      }
    }
    if (arm_object_[k] < 0) continue;
    ++in_gate;
    any_contact = any_contact || frames[k].contact;
    shareable = shareable && frames[k].force_equation.valid && objects_[arm_object_[k]]->model().IsGeometric();
    if (best < nearest_gap) nearest_gap = best, nearest = k;
  }
  // The arm frames share one arm torque (tau_ext = sum_k J_k^T f_k), so their forces are not independent: with
  // several frames in a gate the pushes are solved together along their push directions (fig. 3.12 (c):
  // end-effector and elbow at once), each on its object. Where that is not possible (an object that is not a
  // panel) only the nearest frame acts, and only while its force is above the threshold: counting each frame's
  // full force would double the push.
  bool shared = false;
  if (any_contact && in_gate >= 2 && shareable) {
    int n = 0;
    for (int k = 0; k < count; ++k) {
      if (arm_object_[k] < 0) continue;
      probe.position = frames[k].position;
      probe.velocity = frames[k].velocity;
      probe.force = frames[k].force;
      shared_[n] = k;
      shared_equations_[n] = &frames[k].force_equation;
      shared_directions_[n] = objects_[arm_object_[k]]->ForceDirection(probe);
      ++n;
    }
    shared = n <= kMaxPushes &&
             SharedArmForces(shared_equations_.data(), shared_directions_.data(), n, shared_forces_.data());
    if (shared) {
      double largest = 0.0;
      for (int j = 0; j < n; ++j) largest = std::max(largest, shared_forces_[j].norm());
      for (int j = 0; j < n; ++j) {
        const int k = shared_[j];
        // A force below 1 % of the largest is the fit's noise (a frame that does not touch): it does not act.
        if (!(shared_forces_[j].norm() > 0.01 * largest)) arm_object_[k] = -1;
        arm_force_[k] = shared_forces_[j];
        arm_equation_[k].valid = false;  // resolved
      }
    }
  }
  if (!shared) {
    for (int k = 0; k < count; ++k)
      if (k != nearest || !frames[k].contact) arm_object_[k] = -1;
  }
  EstimatorStatus result = EstimatorStatus::kOk;
  for (int i = 0; i < Count(); ++i) {
    int n = 0;
    for (int k = 0; k < count; ++k) {
      const bool arm = frames_[k].kind == ManipulationFrameKind::kArm;
      if (arm ? arm_object_[k] != i : !frames[k].contact || frames[k].ground_contact) continue;
      contacts_[n].position = frames[k].position;
      contacts_[n].velocity = frames[k].velocity;
      contacts_[n].force = arm_force_[k];  // on the robot, as the object models expect (Q = -J_o^T f, (2.18))
      equations_[n] = arm_equation_[k];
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
    bounding_[i] = 0;
    for (int k = 0; k < count; ++k) {
      if (frames_[k].radius >= 0.0 &&
          objects_[i]->KeepOutOfPanel(frames[k].position, frames_[k].radius)) {
        bounding_[i] |= 1u << k;
      }
    }
  }
  return result;
}

}  // namespace alma::estimator
