// The emulated actuator's law (pure): impedance command, stable PD in hardware-in-the-loop mode.
#include "alma/emulator/emulator.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace alma::emulator {
namespace {

Actuator Enabled(double kp, double kd) {
  Actuator a;
  a.config.scaling.tau_max = 1e6;
  a.state = can::ActuatorState::kEnabled;
  a.command.kp = kp;
  a.command.kd = kd;
  return a;
}

// The wrist roll under the WBC's kd = 2 at 1 kHz: the held explicit law diverges, the stable PD decays.
TEST(Actuator, StablePdDampsTheWristRollInTheLoop) {
  const double I = 0.33e-3, h = 1e-3;
  for (const bool stable : {false, true}) {
    Actuator a = Enabled(0.0, 2.0);
    if (stable) {
      a.stable_pd_period_s = h;
      a.stable_pd_inertia = I;
    }
    a.qd = 1.0;
    for (int k = 0; k < 200; ++k) {
      a.qd += h * a.Torque(0) / I;
      a.q += h * a.qd;
    }
    if (stable) {
      EXPECT_LT(std::abs(a.qd), 1e-6);
    } else {
      EXPECT_GT(std::abs(a.qd), 10.0);
    }
  }
  // A heavy joint sees the plain impedance law.
  Actuator heavy = Enabled(20.0, 2.0);
  heavy.stable_pd_period_s = h;
  heavy.stable_pd_inertia = 50.0;
  heavy.command.q = 0.3;
  heavy.command.tau = 1.0;
  Actuator plain = heavy;
  plain.stable_pd_period_s = 0.0;
  EXPECT_NEAR(heavy.Torque(0), plain.Torque(0), 1e-3 * std::abs(plain.Torque(0)));
}

}  // namespace
}  // namespace alma::emulator
