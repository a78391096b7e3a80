#pragma once
// CAN bus layout and actuator scaling (config/hw/alma_c_can.yaml, docs/can-protocol.md):
//
//   cycle_hz: 1000
//   buses:
//     - name: leg_lf
//       interface: user:leg_lf          # socketcan:can0 on the robot
//       bitrate: 1000000
//       actuators:
//         - {joint: LF_HAA, node: 1, tau_max: 100, qd_max: 20, kp_max: 1000, kd_max: 50, q_min: -12.5, q_max: 12.5}
//
// Every key is validated with the runtime's ParamSchema (messages name the file, line and key path).
#include <string>
#include <vector>

#include "alma/can/protocol.hpp"

namespace YAML {
class Node;
}

namespace alma::can {

struct ActuatorConfig {
  std::string joint;
  int node = 0;
  Scaling scaling;
  // Emulator only (hw/emulator): rotor-side dynamics of the standalone mode, watchdog, temperature.
  double inertia = 0.05;   ///< kg m^2
  double damping = 0.1;    ///< N m s / rad
  double watchdog_ms = 50; ///< no COMMAND this long while enabled -> damping (kd = damping_kd), fault bit 4
  double damping_kd = 2.0; ///< N m s / rad
  int temperature_c = 35;
};

struct BusConfig {
  std::string name, interface;
  int bitrate = 1000000;
  std::vector<ActuatorConfig> actuators;
};

struct CanConfig {
  std::string source;
  double cycle_hz = 1000.0;
  std::vector<BusConfig> buses;
  /// Bus and actuator index of a joint; false if no actuator drives it.
  bool Find(const std::string& joint, int& bus, int& actuator) const;
  size_t NumActuators() const;
};

/// Throws alma::runtime::ParamError (every problem, file:line: key path: expectation) or std::runtime_error.
CanConfig LoadCanConfig(const std::string& path);
CanConfig ParseCanConfig(const YAML::Node& root, const std::string& source);

/// Worst-case bits on the wire of one classic CAN data frame with an 11-bit id and `bytes` data bytes, with
/// worst-case bit stuffing and the 3-bit interframe space: 8 s + 47 + floor((34 + 8 s - 1) / 4).
int WorstCaseFrameBits(int bytes);

struct BusLoad {
  std::string name;
  int frames_per_cycle = 0;
  int bits_per_cycle = 0;
  double load = 0.0;  ///< bits_per_cycle * cycle_hz / bitrate
};
/// Per cycle and bus: one COMMAND (8 bytes) and one STATUS (7 bytes) per actuator.
std::vector<BusLoad> ComputeBusLoad(const CanConfig& config);

}  // namespace alma::can
