#pragma once
// Effective joint inertias for the stable PD of the joint law (joint_law.hpp), from the robot model.
#include <Eigen/Core>

#include <string>
#include <vector>

namespace alma::joint_driver {

/// Each named joint's effective inertia [kg m^2]: 1 / (M_jj^-1)_ii of the joint-space block of the mass matrix
/// (base held, every other joint free: the smallest inertia a torque on joint i meets), the minimum over a few
/// poses (all joints at 0 and at +-0.8 rad). Throws std::runtime_error naming the file or a joint it lacks.
Eigen::VectorXd JointInertiasFromUrdf(const std::string& urdf_path, const std::vector<std::string>& joint_names);

}  // namespace alma::joint_driver
