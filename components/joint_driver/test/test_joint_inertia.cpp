// Effective joint inertias of the stable PD (joint_inertia.hpp) on ALMA C.
#include "alma/joint_driver/joint_inertia.hpp"
#include "alma/joint_driver/limits.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

namespace alma::joint_driver {
namespace {

TEST(JointInertia, AlmaCWristIsSmallAndHipsAreLarge) {
  const std::string urdf = std::string(ALMA_SOURCE_DIR) + "/config/robot/alma_c.urdf";
  const Eigen::VectorXd I = JointInertiasFromUrdf(urdf, AlmaJointNames());
  ASSERT_EQ(I.size(), 18);
  for (int i = 0; i < I.size(); ++i) EXPECT_GT(I[i], 0.0) << AlmaJointNames()[i];
  // ARM_WR_ROT turns the gripper about its own axis: at most the gripper's izz (0.75e-3 kg m^2), less where the
  // forearm roll, parallel to it at WR_FLE = 0 and free here, gives way; LF_HFE moves a whole leg.
  EXPECT_GT(I[17], 0.2e-3);
  EXPECT_LT(I[17], 0.76e-3);
  EXPECT_GT(I[1], 50 * I[17]);
  EXPECT_THROW(JointInertiasFromUrdf(urdf, {"NO_SUCH_JOINT"}), std::runtime_error);
}

}  // namespace
}  // namespace alma::joint_driver
