#pragma once
// Joint limits for the driver from the robot URDF (effort and velocity of each named joint).
#include "alma/joint_driver/joint_law.hpp"

#include <string>
#include <vector>

namespace alma::joint_driver {

/// Reads <limit effort velocity> of `joint_names` (in that order) from a URDF file into tau_max / qd_max and
/// sets kd_damping to `kd_damping`. Throws std::runtime_error naming the file and joint when one is missing or
/// has no positive effort/velocity limit.
JointLawConfig LimitsFromUrdf(const std::string& urdf_path, const std::vector<std::string>& joint_names,
                              double kd_damping);

/// The 18 ALMA C joint names in the order of docs/notation.md (the order of every JointState / JointCommand).
const std::vector<std::string>& AlmaJointNames();

}  // namespace alma::joint_driver
