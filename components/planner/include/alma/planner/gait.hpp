#pragma once
/// Gait mode schedules for the four feet (thesis 2.1.3): which feet are in stance at a time, and the swing
/// normal-velocity reference v*(t) of (2.9).
#include <array>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace alma::planner {

constexpr int kNumFeet = 4;  ///< LF, RF, LH, RH (docs/notation.md)
using StanceFlags = std::array<bool, kNumFeet>;

/// One phase of a periodic gait: which feet stand, for how long.
struct GaitPhase {
  StanceFlags stance{true, true, true, true};
  double duration = 1.0;  ///< [s]
};

/// A periodic sequence of phases (stance, trot, paw-up, or custom), started at `start_time`.
/// Stance(t) and SwingNormalVelocity(foot, t) are pure functions of time (no allocation).
class Gait {
 public:
  Gait() = default;
  Gait(std::string name, std::vector<GaitPhase> phases, double swing_height);

  /// All four feet on the ground.
  static Gait Stance();
  /// Diagonal pairs (LF+RH, RF+LH) alternate; each swing lasts `swing_duration`.
  static Gait Trot(double swing_duration = 0.35, double swing_height = 0.08);
  /// One leg held up (e.g. LF paw-up for foot manipulation); `foot` index in LF, RF, LH, RH order. The foot is
  /// raised to `height` over the first `lift_duration` of the paw-up (then held there: v*(t) = 0).
  static Gait PawUp(int foot, double height = 0.0, double lift_duration = 0.3);
  /// "stance", "trot", "paw_up_lf" ... "paw_up_rh"; throws std::invalid_argument with the known names otherwise.
  static Gait FromName(const std::string& name, double paw_height = 0.0);

  const std::string& Name() const { return name_; }
  StanceFlags Stance(double t) const;
  /// v*(t) of (2.9): normal (z) velocity reference of a swinging foot, a smooth lift-and-lower profile
  /// z(s) = h * 64 s^3 (1 - s)^3 over the swing phase s in [0, 1]; 0 for a permanently lifted foot.
  double SwingNormalVelocity(int foot, double t) const;
  /// Time shift (e.g. to start a gait at the current MPC time).
  void SetStartTime(double t0) { start_time_ = t0; }
  /// All four feet stand for `seconds` after the start time before the schedule begins (e.g. time to move the
  /// CoM over the support triangle before a paw-up).
  void SetLeadIn(double seconds) { lead_in_ = seconds; }
  double LeadIn() const { return lead_in_; }
  /// From task time `time` on, the feet follow `next` (started at `time`: a paw-up lifts its foot from there), e.g.
  /// trot, then paw-up when the foot is needed for manipulation (thesis 3.2, fig. 3.5). Replaces an earlier switch.
  void SwitchAt(double time, const Gait& next);
  double SwitchTime() const { return switch_time_; }
  double Period() const { return period_; }

 private:
  /// Phase index and time within the phase at time t.
  int PhaseAt(double t, double* time_in_phase) const;

  std::string name_ = "stance";
  std::vector<GaitPhase> phases_{GaitPhase{}};
  double period_ = 1.0;
  double swing_height_ = 0.0;
  double lift_duration_ = 0.3;  ///< single-phase (paw-up) gaits: time to raise the lifted foot
  double start_time_ = 0.0;
  double lead_in_ = 0.0;
  std::shared_ptr<const Gait> next_;  ///< the gait after switch_time_ (none: null)
  double switch_time_ = std::numeric_limits<double>::infinity();
};

}  // namespace alma::planner
