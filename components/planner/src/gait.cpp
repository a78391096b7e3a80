#include "alma/planner/gait.hpp"

#include <cmath>
#include <stdexcept>

namespace alma::planner {

Gait::Gait(std::string name, std::vector<GaitPhase> phases, double swing_height)
    : name_(std::move(name)), phases_(std::move(phases)), swing_height_(swing_height) {
  if (phases_.empty()) throw std::invalid_argument("gait '" + name_ + "': no phases");
  period_ = 0.0;
  for (const auto& phase : phases_) {
    if (!(phase.duration > 0.0)) throw std::invalid_argument("gait '" + name_ + "': phase duration must be > 0");
    period_ += phase.duration;
  }
}

Gait Gait::Stance() { return Gait("stance", {GaitPhase{{true, true, true, true}, 1.0}}, 0.0); }

Gait Gait::Trot(double swing_duration, double swing_height) {
  // LF RF LH RH: LF+RH swing, then RF+LH swing.
  return Gait("trot",
              {GaitPhase{{false, true, true, false}, swing_duration}, GaitPhase{{true, false, false, true}, swing_duration}},
              swing_height);
}

Gait Gait::PawUp(int foot, double height, double lift_duration) {
  if (foot < 0 || foot >= kNumFeet) throw std::invalid_argument("paw-up gait: foot index out of range");
  if (height < 0.0 || !(lift_duration > 0.0))
    throw std::invalid_argument("paw-up gait: height must be >= 0 and lift_duration > 0");
  StanceFlags flags{true, true, true, true};
  flags[foot] = false;
  static const char* names[kNumFeet] = {"paw_up_lf", "paw_up_rf", "paw_up_lh", "paw_up_rh"};
  Gait gait(names[foot], {GaitPhase{flags, 1.0}}, height);
  gait.lift_duration_ = lift_duration;
  return gait;
}

Gait Gait::FromName(const std::string& name, double paw_height) {
  if (name == "stance") return Stance();
  if (name == "trot") return Trot();
  static const char* paw[kNumFeet] = {"paw_up_lf", "paw_up_rf", "paw_up_lh", "paw_up_rh"};
  for (int i = 0; i < kNumFeet; ++i)
    if (name == paw[i]) return PawUp(i, paw_height);
  throw std::invalid_argument("unknown gait '" + name + "' (known: stance, trot, paw_up_lf, paw_up_rf, paw_up_lh, paw_up_rh)");
}

int Gait::PhaseAt(double t, double* time_in_phase) const {
  double local = std::fmod(t - start_time_, period_);
  if (local < 0.0) local += period_;
  for (int i = 0; i < static_cast<int>(phases_.size()); ++i) {
    if (local < phases_[i].duration || i + 1 == static_cast<int>(phases_.size())) {
      *time_in_phase = local;
      return i;
    }
    local -= phases_[i].duration;
  }
  *time_in_phase = 0.0;
  return 0;
}

void Gait::SwitchAt(double time, const Gait& next) {
  if (!std::isfinite(time)) throw std::invalid_argument("gait switch: time must be finite");
  auto g = std::make_shared<Gait>(next);
  g->SetStartTime(time);
  g->SetLeadIn(0.0);
  next_ = std::move(g);
  switch_time_ = time;
  name_ += " then " + next.Name();
}

StanceFlags Gait::Stance(double t) const {
  if (next_ && t >= switch_time_) return next_->Stance(t);
  if (t < start_time_ + lead_in_) return StanceFlags{true, true, true, true};
  double tau = 0.0;
  return phases_[PhaseAt(t - lead_in_, &tau)].stance;
}

double Gait::SwingNormalVelocity(int foot, double t) const {
  if (next_ && t >= switch_time_) return next_->SwingNormalVelocity(foot, t);
  if (t < start_time_ + lead_in_) return 0.0;
  double tau = 0.0;
  const GaitPhase& phase = phases_[PhaseAt(t - lead_in_, &tau)];
  if (phase.stance[foot]) return 0.0;
  if (phases_.size() == 1) {
    // A permanently lifted foot: raised to the height h over the lift duration T (z = h (3 s^2 - 2 s^3)), then held.
    const double since = t - start_time_ - lead_in_, T = lift_duration_;
    if (since >= T) return 0.0;
    const double s = since / T;
    return swing_height_ * 6.0 * s * (1.0 - s) / T;
  }
  // z(s) = h 64 s^3 (1-s)^3, s = tau / T: zero height and velocity at lift-off and touch-down, peak h at s = 1/2.
  const double T = phase.duration;
  const double s = tau / T;
  const double dz_ds = swing_height_ * 64.0 * (3.0 * s * s * std::pow(1.0 - s, 3) - 3.0 * std::pow(s, 3) * (1.0 - s) * (1.0 - s));
  return dz_ds / T;
}

}  // namespace alma::planner
