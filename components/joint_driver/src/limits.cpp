#include "alma/joint_driver/limits.hpp"

#include <urdf_parser/urdf_parser.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace alma::joint_driver {

const std::vector<std::string>& AlmaJointNames() {
  static const std::vector<std::string> names = {
      "LF_HAA", "LF_HFE", "LF_KFE", "RF_HAA", "RF_HFE", "RF_KFE", "LH_HAA", "LH_HFE", "LH_KFE",
      "RH_HAA", "RH_HFE", "RH_KFE", "ARM_SH_ROT", "ARM_SH_FLE", "ARM_EL_FLE", "ARM_EL_ROT", "ARM_WR_FLE", "ARM_WR_ROT"};
  return names;
}

JointLawConfig LimitsFromUrdf(const std::string& urdf_path, const std::vector<std::string>& joint_names,
                              double kd_damping) {
  std::ifstream in(urdf_path);
  if (!in) throw std::runtime_error("joint driver: URDF file '" + urdf_path + "' cannot be opened");
  std::stringstream ss;
  ss << in.rdbuf();
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(ss.str());
  if (!model) throw std::runtime_error("joint driver: '" + urdf_path + "' is not a valid URDF");
  const auto n = static_cast<Eigen::Index>(joint_names.size());
  JointLawConfig c;
  c.tau_max.resize(n);
  c.qd_max.resize(n);
  c.kd_damping = Eigen::VectorXd::Constant(n, kd_damping);
  for (Eigen::Index j = 0; j < n; ++j) {
    const auto joint = model->getJoint(joint_names[j]);
    if (!joint) throw std::runtime_error("joint driver: '" + urdf_path + "' has no joint '" + joint_names[j] + "'");
    if (!joint->limits || !(joint->limits->effort > 0.0) || !(joint->limits->velocity > 0.0)) {
      throw std::runtime_error("joint driver: '" + urdf_path + "': joint '" + joint_names[j] +
                               "' needs <limit effort> and <limit velocity> > 0");
    }
    c.tau_max[j] = joint->limits->effort;
    c.qd_max[j] = joint->limits->velocity;
  }
  c.Validate();
  return c;
}

}  // namespace alma::joint_driver
