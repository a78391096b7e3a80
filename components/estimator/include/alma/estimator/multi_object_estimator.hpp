#pragma once
/// Open-loop estimates of several objects under several candidate manipulation contacts (thesis 3.5), DDS-free.
///
/// Every object sees every manipulation frame of the StateEstimator; a frame acts on an object when it passes that
/// object's contact gate (ObjectEstimator: gap at most the frame's max gap, on the robot's side of the panel,
/// pushing). Attribution: the arm frames share one external arm torque (each frame's force alone explains all of
/// it). Each arm frame acts on the object nearest to it whose gate it passes; when several are in a gate their
/// pushes are solved together from that torque (SharedArmForces; only the nearest acts if one of the objects is
/// not a panel), so that a push is never counted twice. A foot's force is its own leg's, so every foot acts on every
/// object whose gate it passes. A frame acts only while its contact flag is set (|f| above the threshold), a foot
/// only while it is not in stance (its leg then carries the ground's force, whose friction part a leg's three
/// torques cannot tell from a push). After the force step every frame with a radius bounds every door from below
/// by non-penetration (ObjectEstimator::KeepOutOfPanel): a stance foot holds a spring door, a kick the force
/// estimate under-reads still opens it.
/// Capacity is fixed at construction; Step() allocates nothing and throws nothing.
#include "alma/estimator/object_estimator.hpp"
#include "alma/estimator/state_estimator.hpp"

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

namespace alma::estimator {

class MultiObjectEstimator {
 public:
  static constexpr int kMaxObjects = 8;

  /// One candidate contact: its kind and its contact gate [m] (max gap, (2.13)/(2.14)).
  struct FrameGate {
    ManipulationFrameKind kind = ManipulationFrameKind::kArm;
    double max_gap = 0.03;
    double radius = -1.0;  ///< its sphere [m], kept out of door panels (KeepOutOfPanel); < 0: no bound
  };

  /// At most kMaxManipulationFrames frames, gates finite and >= 0, radii finite; throws std::invalid_argument otherwise.
  explicit MultiObjectEstimator(const std::vector<FrameGate>& frames);

  /// Adds an object (at most kMaxObjects; throws std::invalid_argument on a null or a full set). Its own
  /// SetContactGate is not used (the frames' gates are); SetMirroredContactSide is.
  void AddObject(std::unique_ptr<ObjectEstimator> object);

  /// Steps every object by dt (<= 0: each object's nominal dt) under `frames` (count = the number of FrameGates,
  /// StateEstimator order). Returns kOk, or the first object's error status (that object's state is unchanged,
  /// the others still step); kBadInput if count does not match.
  EstimatorStatus Step(const ManipulationContact* frames, int count, double dt = 0.0);

  int Count() const { return static_cast<int>(objects_.size()); }
  const ObjectEstimator& object(int i) const { return *objects_[i]; }
  ObjectEstimator& object(int i) { return *objects_[i]; }
  int FrameCount() const { return frame_count_; }
  /// Frames that acted on object i in the last Step (bit k: frame k), after its gate.
  std::uint32_t ActingFrames(int i) const { return acting_[i]; }
  /// Frames whose sphere moved object i's estimate out of its panel in the last Step (bit k: frame k).
  std::uint32_t BoundingFrames(int i) const { return bounding_[i]; }

 private:
  int frame_count_ = 0;
  std::array<FrameGate, kMaxManipulationFrames> frames_{};
  std::vector<std::unique_ptr<ObjectEstimator>> objects_;  ///< reserved for kMaxObjects
  std::array<std::uint32_t, kMaxObjects> acting_{};
  std::array<std::uint32_t, kMaxObjects> bounding_{};
  std::array<planner::ContactKinematics, kMaxManipulationFrames> contacts_;  ///< per object: the frames passed on
  std::array<double, kMaxManipulationFrames> gaps_{};
  std::array<ForceEquation, kMaxManipulationFrames> equations_{};
  // Arm attribution per frame: its object (-1: none), the force and equation it acts with.
  std::array<int, kMaxManipulationFrames> arm_object_{};
  std::array<Eigen::Vector3d, kMaxManipulationFrames> arm_force_;
  std::array<ForceEquation, kMaxManipulationFrames> arm_equation_{};
  // Shared arm pushes (SharedArmForces) of the frames in a gate.
  std::array<int, kMaxManipulationFrames> shared_{};
  std::array<const ForceEquation*, kMaxManipulationFrames> shared_equations_{};
  std::array<Eigen::Vector3d, kMaxManipulationFrames> shared_directions_;
  std::array<Eigen::Vector3d, kMaxManipulationFrames> shared_forces_;
  std::array<int, kMaxManipulationFrames> frame_of_{};  ///< contacts_[c] is frame frame_of_[c]
};

}  // namespace alma::estimator
