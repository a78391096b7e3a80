// URDF loading: ALMA C, the third-party ANYmal C description, joint ordering, and every bad-input case.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include "alma/model/centroidal_kinematics.hpp"
#include "test_util.hpp"

namespace alma::model::test {
namespace {

const std::vector<std::string> kAlmaJoints = {
    "LF_HAA", "LF_HFE", "LF_KFE", "RF_HAA", "RF_HFE", "RF_KFE", "LH_HAA", "LH_HFE", "LH_KFE",
    "RH_HAA", "RH_HFE", "RH_KFE", "ARM_SH_ROT", "ARM_SH_FLE", "ARM_EL_FLE", "ARM_EL_ROT", "ARM_WR_FLE", "ARM_WR_ROT"};

TEST(ModelLoading, AlmaCHasTheNotationLayout) {
  const Model m = Model::FromUrdfFile(AlmaCUrdf(), ModelOptions::AlmaC());
  EXPECT_TRUE(m.floating_base());
  EXPECT_EQ(m.nj(), 18);
  EXPECT_EQ(m.nq(), 25);
  EXPECT_EQ(m.nv(), 24);
  EXPECT_EQ(m.joint_names(), kAlmaJoints);
  EXPECT_NEAR(m.total_mass(), 56.8, 1e-9);
  for (const char* f : {"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT", "ARM_EE", "ARM_ELBOW"}) {
    EXPECT_TRUE(m.HasFrame(f)) << f;
  }
  EXPECT_EQ(DefaultContactFrames(m),
            (std::vector<std::string>{"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT", "ARM_EE", "ARM_ELBOW"}));
  // Limits from the URDF: HAA mirrored, 80 Nm / 7.5 rad/s on the legs.
  EXPECT_DOUBLE_EQ(m.lower_position_limit()[0], -0.72);
  EXPECT_DOUBLE_EQ(m.upper_position_limit()[0], 0.49);
  EXPECT_DOUBLE_EQ(m.lower_position_limit()[3], -0.49);
  EXPECT_DOUBLE_EQ(m.upper_position_limit()[3], 0.72);
  for (int j = 0; j < 12; ++j) {
    EXPECT_DOUBLE_EQ(m.effort_limit()[j], 80.0);
    EXPECT_DOUBLE_EQ(m.velocity_limit()[j], 7.5);
  }
  // Default options give the same notation order.
  EXPECT_EQ(Model::FromUrdfFile(AlmaCUrdf()).joint_names(), kAlmaJoints);
  // Any other preferred order is honoured, the rest alphabetical: a different but valid depth-first order.
  ModelOptions arm_first;
  arm_first.joint_order = {"ARM_SH_ROT"};
  const Model alpha = Model::FromUrdfFile(AlmaCUrdf(), arm_first);
  EXPECT_EQ(alpha.joint_names()[0], "ARM_SH_ROT");
  EXPECT_EQ(alpha.joint_names()[5], "ARM_WR_ROT");
  EXPECT_EQ(alpha.joint_names()[6], "LF_HAA");
  EXPECT_EQ(alpha.joint_names()[9], "LH_HAA");  // alphabetical after the listed ones
  EXPECT_EQ(alpha.nv(), 24);
}

TEST(ModelLoading, FixedJointsAreMergedAndFramesKept) {
  const Model m = Model::FromUrdfFile(Fixture("serial_arm.urdf"), ModelOptions{false, {}});
  EXPECT_EQ(m.nj(), 6);
  EXPECT_EQ(m.nq(), 6);
  EXPECT_EQ(m.nv(), 6);
  EXPECT_EQ(m.joint_names(), (std::vector<std::string>{"j1", "j2", "j3", "j4_slide", "j5", "j6"}));
  EXPECT_NEAR(m.total_mass(), 4.0 + 2.5 + 2.0 + 0.4 + 1.2 + 0.6 + 0.5 + 0.3, 1e-12);
  // link2 carries the fixed sensor's 0.4 kg.
  EXPECT_NEAR(m.bodies()[2].mass, 2.4, 1e-12);
  EXPECT_TRUE(m.HasFrame("link2_sensor"));
  EXPECT_EQ(m.frames()[m.FrameIndex("link2_sensor")].body, 2);
  EXPECT_TRUE(std::isinf(m.upper_position_limit()[5]));  // continuous
  EXPECT_EQ(m.bodies()[4].type, JointType::kPrismatic);
}

TEST(ModelLoading, AnymalCDescriptionLoads) {
  ALMA_SKIP_WITHOUT_ANYMAL();
  const Model m = Model::FromUrdfFile(AnymalUrdf());
  EXPECT_EQ(m.nj(), 12);
  EXPECT_EQ(m.nv(), 18);
  EXPECT_EQ(m.num_bodies(), 13);
  EXPECT_EQ(m.joint_names(), std::vector<std::string>(kAlmaJoints.begin(), kAlmaJoints.begin() + 12));
  EXPECT_EQ(m.frames().size(), 78u);
  EXPECT_NEAR(m.total_mass(), 52.13485, 1e-4);  // sum of every <mass> in the file
  for (const char* f : {"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"}) EXPECT_TRUE(m.HasFrame(f));
}

/// Expects a ModelError whose message contains every one of `parts`.
void ExpectError(const std::string& file, const std::vector<std::string>& parts) {
  try {
    Model::FromUrdfFile(Fixture(file));
    ADD_FAILURE() << file << ": no error";
  } catch (const ModelError& e) {
    const std::string msg = e.what();
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
  }
}

TEST(ModelBadInput, MalformedUrdf) { ExpectError("bad_malformed.urdf", {"bad_malformed.urdf", "malformed URDF"}); }
TEST(ModelBadInput, LinkWithoutInertia) {
  ExpectError("bad_no_inertia.urdf", {"bad_no_inertia.urdf", "link 'UPPER'", "J1", "no inertia"});
}
TEST(ModelBadInput, NonPositiveMass) {
  ExpectError("bad_zero_mass.urdf", {"bad_zero_mass.urdf", "link 'UPPER'", "mass must be positive"});
}
TEST(ModelBadInput, NonPositiveInertia) {
  ExpectError("bad_negative_inertia.urdf", {"bad_negative_inertia.urdf", "link 'UPPER'", "inertia is not positive"});
}
TEST(ModelBadInput, UnsupportedJointType) {
  ExpectError("bad_planar_joint.urdf", {"bad_planar_joint.urdf", "joint 'SLIDER'", "unsupported joint type 'planar'"});
}
TEST(ModelBadInput, DisconnectedTree) {
  ExpectError("bad_disconnected.urdf", {"bad_disconnected.urdf", "ORPHAN"});
  ExpectError("bad_missing_child.urdf", {"bad_missing_child.urdf", "GHOST"});
}
TEST(ModelLoading, MasslessIntermediateBodyIsAccepted) {
  // Two revolute joints with a massless link between them (a universal joint): the outer link carries the mass.
  const std::string xml = R"(<robot name="u"><link name="base"/>
    <joint name="U1" type="revolute"><parent link="base"/><child link="cross"/><axis xyz="1 0 0"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    <link name="cross"/>
    <joint name="U2" type="revolute"><parent link="cross"/><child link="arm"/><axis xyz="0 1 0"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    <link name="arm"><inertial><origin xyz="0 0 -0.5"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link></robot>)";
  const Model m = Model::FromUrdfString(xml, ModelOptions{false, {}}, "universal.urdf");
  EXPECT_EQ(m.nv(), 2);
  Data<double> d(m);
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(2, 0.3);
  const Eigen::MatrixXd M = Crba(m, d, q);
  EXPECT_GT(M.ldlt().vectorD().minCoeff(), 0.0);
}

TEST(ModelBadInput, MissingFile) {
  EXPECT_THROW(Model::FromUrdfFile(Fixture("does_not_exist.urdf")), ModelError);
}
TEST(ModelBadInput, UnknownContactFrame) {
  const Model m = Model::FromUrdfFile(AlmaCUrdf(), ModelOptions::AlmaC());
  try {
    CentroidalKinematics ck(m, {"LF_FOOT", "ARM_HAND"});
    ADD_FAILURE() << "no error";
  } catch (const ModelError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("alma_c.urdf: frame 'ARM_HAND' not found; known frames: "), std::string::npos) << msg;
    EXPECT_NE(msg.find("ARM_EE"), std::string::npos) << msg;
  }
}
TEST(ModelBadInput, UnknownJointInPreferredOrder) {
  ModelOptions o = ModelOptions::AlmaC();
  o.joint_order.push_back("ARM_GRIPPER");
  try {
    Model::FromUrdfFile(AlmaCUrdf(), o);
    ADD_FAILURE() << "no error";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("joint 'ARM_GRIPPER'"), std::string::npos) << e.what();
  }
}
TEST(ModelBadInput, FloatingJointInsideTheTree) {
  const std::string xml = R"(<robot name="r"><link name="a"><inertial><mass value="1"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
    <joint name="FREE" type="floating"><parent link="a"/><child link="b"/></joint>
    <link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
    </inertial></link></robot>)";
  try {
    Model::FromUrdfString(xml, {}, "inline.urdf");
    ADD_FAILURE() << "no error";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("inline.urdf: joint 'FREE': unsupported joint type 'floating'"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace alma::model::test
