// The estimator component over DDS: standing Imu + JointState in, RobotState (valid after convergence) out; an
// arm push on a door gives an estimated ObjectState; use_ground_truth republishes the truth; bad parameters fail.
#include "alma/estimator/estimator_component.hpp"
#include "alma/model/algorithms.hpp"
#include "alma/runtime/host.hpp"
#include "alma/runtime/registry.hpp"
#include "alma/runtime/testing.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <thread>

ALMA_REGISTER_COMPONENT(alma::estimator::EstimatorComponent, "estimator", "state estimator (test registration)");

namespace alma::estimator {
namespace {

using namespace alma::runtime;
using Eigen::Vector3d;

/// Standing ALMA C (DefaultStandingPose-like joints), base at the origin with identity orientation.
struct Standing {
  std::shared_ptr<const model::Model> model;
  Eigen::VectorXd q;        ///< generalized positions with the base at (0, 0, 0)
  Eigen::VectorXd gravity;  ///< g(q)
  Eigen::Matrix<double, 6, Eigen::Dynamic> J_ee;
  std::array<Eigen::Matrix<double, 6, Eigen::Dynamic>, 4> J_feet;
  Vector3d ee;              ///< ARM_EE relative to the base
  Vector3d lf;              ///< LF_FOOT relative to the base
  double lowest_foot = 0;   ///< foot frame z relative to the base
};

Standing MakeStanding() {
  Standing s;
  s.model = std::make_shared<const model::Model>(
      model::Model::FromUrdfFile(EstimatorComponent::DefaultUrdf(), model::ModelOptions::AlmaC()));
  const auto& m = *s.model;
  s.q = m.Neutral();
  for (int leg = 0; leg < 4; ++leg) {
    s.q[7 + 3 * leg + 1] = leg < 2 ? 0.6 : -0.6;
    s.q[7 + 3 * leg + 2] = leg < 2 ? -1.2 : 1.2;
  }
  s.q[7 + 14] = 2.0;
  s.q[7 + 16] = 0.6;
  model::Data<double> d(m);
  s.gravity = model::Gravity(m, d, s.q);
  model::ForwardKinematics(m, d, s.q);
  s.lowest_foot = d.frame_position[m.FrameIndex("LF_FOOT")].z();
  s.ee = d.frame_position[m.FrameIndex("ARM_EE")];
  s.lf = d.frame_position[m.FrameIndex("LF_FOOT")];
  s.J_ee = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, m.nv());
  model::FrameJacobian(m, d, m.FrameIndex("ARM_EE"), s.J_ee);
  const char* feet[4] = {"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"};
  for (int i = 0; i < 4; ++i) {
    s.J_feet[i] = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, m.nv());
    model::FrameJacobian(m, d, m.FrameIndex(feet[i]), s.J_feet[i]);
  }
  return s;
}

/// `lf_push`: an extra force on the robot at the left-front foot (a foot pushing something while it stands).
void FillSensors(const Standing& s, const Vector3d& ee_force, uint64_t k, msg::Imu& imu, msg::JointState& js,
                 const Vector3d& lf_push = Vector3d::Zero()) {
  FillHeader(imu.header(), 1000000ull * k, k, "base");
  imu.orientation() = {0.0, 0.0, 0.0, 1.0};
  imu.angular_velocity() = {0.0, 0.0, 0.0};
  imu.linear_acceleration() = {0.0, 0.0, 9.81};
  imu.orientation_valid(true);
  FillHeader(js.header(), 1000000ull * k, k, "");
  for (int i = 0; i < 18; ++i) {
    js.q()[i] = s.q[7 + i];
    js.qd()[i] = 0.0;
    js.tau()[i] = s.gravity[6 + i];
  }
  // Each leg carries a quarter of the weight: tau_leg = g_leg - J_leg^T f.
  const Vector3d foot_force(0.0, 0.0, 0.25 * s.model->total_mass() * 9.81);
  for (int leg = 0; leg < 4; ++leg) {
    const Vector3d f = leg == 0 ? Vector3d(foot_force + lf_push) : foot_force;
    const Eigen::Vector3d t = -s.J_feet[leg].block<3, 3>(0, 6 + 3 * leg).transpose() * f;
    for (int j = 0; j < 3; ++j) js.tau()[3 * leg + j] += t[j];
  }
  // Arm pushing: tau_arm = g_arm - J_arm^T f (f on the robot at ARM_EE).
  const Eigen::Matrix<double, 6, 1> tau_arm = -s.J_ee.block<3, 6>(0, 18).transpose() * ee_force;
  for (int i = 0; i < 6; ++i) js.tau()[12 + i] += tau_arm[i];
}

TEST(EstimatorComponent, StandingRobotStateBecomesValid) {
  testkit::ShmGuard shm;
  const Standing s = MakeStanding();
  Participant test_side("test", testkit::IsolatedTransport());
  Publisher<msg::Imu> imu_pub(test_side, "/alma/imu", QosProfile::kSensor);
  Publisher<msg::JointState> js_pub(test_side, "/alma/joint_state", QosProfile::kSensor);
  Subscription<msg::RobotState> state_sub(test_side, "/alma/robot_state", QosProfile::kState);
  Participant host_side("host", testkit::IsolatedTransport());
  ComponentHost host(host_side);
  host.Add({"estimator", "estimator", YAML::Load("rate_hz: 400\nground_height: 0.03\nconvergence_updates: 50"),
            "<test>", ""});
  host.Start();
  // Every endpoint matched before the first sample (a reader that matches late can miss the start).
  ASSERT_TRUE(testkit::WaitUntil([&] {
    return imu_pub.MatchedSubscriptions() > 0 && js_pub.MatchedSubscriptions() > 0 && state_sub.MatchedPublishers() > 0;
  }));
  msg::Imu imu{};
  msg::JointState js{};
  uint64_t k = 0;
  msg::RobotState rs{};
  ASSERT_TRUE(testkit::WaitUntil([&] {
    FillSensors(s, Vector3d::Zero(), k++, imu, js);
    js_pub.Publish(js);
    imu_pub.Publish(imu);
    return state_sub.Latest(rs) && rs.valid();
  }, std::chrono::seconds(60), std::chrono::milliseconds(2)));
  EXPECT_NEAR(rs.base_position()[2], 0.03 - s.lowest_foot, 1e-4);
  EXPECT_NEAR(rs.base_position()[0], 0.0, 1e-4);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(rs.base_linear_velocity()[i], 0.0, 1e-3);
  EXPECT_NEAR(rs.base_orientation()[3], 1.0, 1e-12);
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(rs.contact()[i]);
    EXPECT_NEAR(rs.contact_force()[3 * i + 2], 0.25 * s.model->total_mass() * 9.81, 1e-6) << "foot " << i;
    EXPECT_NEAR(rs.contact_force()[3 * i + 0], 0.0, 1e-6) << "foot " << i;
  }
  EXPECT_FALSE(rs.contact()[4]);  // no arm push
  EXPECT_EQ(rs.q()[1], s.q[8]);
  EXPECT_EQ(FrameId(rs.header()), "world");
  host.RequestStop();
  host.Join();
  EXPECT_FALSE(host.AnyFailed());
}

TEST(EstimatorComponent, ArmPushOpensTheEstimatedDoor) {
  testkit::ShmGuard shm;
  const Standing s = MakeStanding();
  const double base_z = 0.03 - s.lowest_foot;
  const Vector3d ee = s.ee + Vector3d(0, 0, base_z);
  // Door in front of the robot: panel along +y from the hinge, its robot-side normal y_O = -x (yaw = pi / 2),
  // surface through the end effector 0.45 m from the hinge.
  const double t = 0.04;
  const Vector3d hinge(ee.x() + 0.5 * t, ee.y() - 0.45, 0.0);
  YAML::Node params = YAML::Load(
      "rate_hz: 400\nground_height: 0.03\nconvergence_updates: 10\n"
      "door: {enabled: true, name: front_door, yaw: 1.5707963267948966, thickness: 0.04, stiffness: 0, damping: 2}");
  params["door"]["hinge_position"] = std::vector<double>{hinge.x(), hinge.y(), hinge.z()};
  Participant test_side("test", testkit::IsolatedTransport());
  Publisher<msg::Imu> imu_pub(test_side, "/alma/imu", QosProfile::kSensor);
  Publisher<msg::JointState> js_pub(test_side, "/alma/joint_state", QosProfile::kSensor);
  Subscription<msg::ObjectState> obj_sub(test_side, "/alma/object_state", QosProfile::kState);
  Participant host_side("host", testkit::IsolatedTransport());
  ComponentHost host(host_side);
  host.Add({"estimator", "estimator", params, "<test>", ""});
  host.Start();
  // Every endpoint matched before the first sample (a reader that matches late can miss the start).
  ASSERT_TRUE(testkit::WaitUntil([&] {
    return imu_pub.MatchedSubscriptions() > 0 && js_pub.MatchedSubscriptions() > 0 && obj_sub.MatchedPublishers() > 0;
  }));
  msg::Imu imu{};
  msg::JointState js{};
  uint64_t k = 0;
  msg::ObjectState os{};
  // The door pushes back on the hand with 20 N along y_O = -x (the robot pushes it open).
  ASSERT_TRUE(testkit::WaitUntil([&] {
    FillSensors(s, Vector3d(-20.0, 0.0, 0.0), k++, imu, js);
    js_pub.Publish(js);
    imu_pub.Publish(imu);
    return obj_sub.Latest(os) && os.count() == 1 && os.objects()[0].q()[0] > 0.01;
  }, std::chrono::seconds(60), std::chrono::milliseconds(2)));
  EXPECT_TRUE(os.objects()[0].estimated());
  EXPECT_EQ(os.objects()[0].kind(), msg::OBJECT_KIND_DOOR);
  EXPECT_STREQ(os.objects()[0].name().data(), "front_door");
  EXPECT_GT(os.objects()[0].v()[0], 0.0);
  host.RequestStop();
  host.Join();
  EXPECT_FALSE(host.AnyFailed());
}

TEST(EstimatorComponent, DoorFromTheSimWorldFile) {
  testkit::ShmGuard shm;
  Participant test_side("test", testkit::IsolatedTransport());
  Publisher<msg::Imu> imu_pub(test_side, "/alma/imu", QosProfile::kSensor);
  Publisher<msg::JointState> js_pub(test_side, "/alma/joint_state", QosProfile::kSensor);
  Subscription<msg::ObjectState> obj_sub(test_side, "/alma/object_state", QosProfile::kState);
  Participant host_side("host", testkit::IsolatedTransport());
  ComponentHost host(host_side);
  // A world file in the sim's format (docs/sim.md): the door starts open at 0.3 rad and its spring closes it.
  const std::string world = ::testing::TempDir() + "estimator_world_" + std::to_string(getpid()) + ".yaml";
  {
    std::ofstream f(world);
    f << "objects:\n"
         "  - {kind: ball, name: ball, radius: 0.1, mass: 0.45, position: [0.6, 0.5, 0.1]}\n"
         "  - {kind: door, name: front, position: [1.1, 0.45, 0.0], yaw: -1.5707963267948966, width: 0.9,\n"
         "     height: 2.0, thickness: 0.04, mass: 10.0, stiffness: 50.0, damping: 2.0, rest_angle: 0.0,\n"
         "     initial_angle: 0.3}\n";
  }
  YAML::Node params;
  params["world"] = world;
  host.Add({"estimator", "estimator", params, "<test>", ""});
  host.Start();
  // Every endpoint matched before the first sample (a reader that matches late can miss the start).
  ASSERT_TRUE(testkit::WaitUntil([&] {
    return imu_pub.MatchedSubscriptions() > 0 && js_pub.MatchedSubscriptions() > 0 && obj_sub.MatchedPublishers() > 0;
  }));
  const Standing s = MakeStanding();
  msg::Imu imu{};
  msg::JointState js{};
  uint64_t k = 0;
  msg::ObjectState os{};
  ASSERT_TRUE(testkit::WaitUntil([&] {
    FillSensors(s, Vector3d::Zero(), k++, imu, js);
    js_pub.Publish(js);
    imu_pub.Publish(imu);
    return obj_sub.Latest(os) && os.count() == 1 && os.header().seq() > 40;
  }, std::chrono::seconds(60), std::chrono::milliseconds(2)));
  std::remove(world.c_str());
  EXPECT_STREQ(os.objects()[0].name().data(), "front");
  // Planner convention: the world's door at theta_sim = 0.3 is theta = -0.3, and the spring (k = 50) closes it.
  EXPECT_GT(os.objects()[0].q()[0], -0.299);
  EXPECT_LT(os.objects()[0].q()[0], 0.3);
  EXPECT_GT(os.objects()[0].v()[0], 0.0);
  host.RequestStop();
  host.Join();
  EXPECT_FALSE(host.AnyFailed());
}

/// Writes a sim world (docs/sim.md) with a ball (objects[0]) and two doors: `tall` (objects[1]) in front of the
/// standing robot's end effector and `low` (objects[2]) in front of its left-front foot. The tall door is written
/// as hand-written sim worlds are (yaw -pi/2, robot on its -y_O side), the low one as the scenario stack writes
/// them (yaw pi/2, robot on its +y_O side, the planner's convention): world_door_side auto finds both sides.
std::string WriteTwoDoorWorld(const Standing& s, const std::string& tag) {
  const double base_z = 0.03 - s.lowest_foot, t = 0.04;
  const Vector3d ee = s.ee + Vector3d(0, 0, base_z), lf = s.lf + Vector3d(0, 0, base_z);
  const std::string world = ::testing::TempDir() + "estimator_" + tag + "_" + std::to_string(getpid()) + ".yaml";
  std::ofstream f(world);
  f.precision(17);
  f << "objects:\n"
       "  - {kind: ball, name: ball, radius: 0.1, mass: 0.45, position: [-1.0, 0.5, 0.1]}\n"
    << "  - {kind: door, name: tall, position: [" << ee.x() + 0.5 * t << ", " << ee.y() + 0.45 << ", "
    << ee.z() - 0.3 << "], yaw: -1.5707963267948966, width: 0.9, height: 1.0, thickness: " << t
    << ", mass: 10.0, stiffness: 0.0, damping: 2.0}\n"
    << "  - {kind: door, name: low, position: [" << lf.x() + 0.5 * t << ", " << lf.y() - 0.1
    << ", 0.0], yaw: 1.5707963267948966, width: 0.2, height: 0.3, thickness: " << t
    << ", mass: 2.0, stiffness: 0.0, damping: 2.0}\n";
  return world;
}

/// Runs the estimator on `world` with the end effector and the left-front foot as manipulation frames, the
/// standing robot pushing with `ee_force` / `lf_push`, until `done` holds for the published ObjectState.
/// `lf_lifted`: the left-front foot is off the ground (schedule [0, 1, 1, 1]; its leg carries only `lf_push`): a
/// stance foot's force is the ground's and does not push a door (docs/estimator.md).
msg::ObjectState RunTwoDoors(const std::string& world, const Vector3d& ee_force, const Vector3d& lf_push,
                             const std::function<bool(const msg::ObjectState&)>& done, bool lf_lifted = false) {
  testkit::ShmGuard shm;
  const Standing s = MakeStanding();
  Participant test_side("test", testkit::IsolatedTransport());
  Publisher<msg::Imu> imu_pub(test_side, "/alma/imu", QosProfile::kSensor);
  Publisher<msg::JointState> js_pub(test_side, "/alma/joint_state", QosProfile::kSensor);
  Subscription<msg::ObjectState> obj_sub(test_side, "/alma/object_state", QosProfile::kState);
  Participant host_side("host", testkit::IsolatedTransport());
  ComponentHost host(host_side);
  YAML::Node params = YAML::Load(
      "rate_hz: 400\nground_height: 0.03\nconvergence_updates: 10\n"
      "manipulation_frames: [ARM_EE, LF_FOOT]\ncontact_gaps: [0.045, 0.05]");
  params["world"] = world;
  if (lf_lifted) params["contact"] = YAML::Load("[0, 1, 1, 1]");
  const Vector3d lf_force =
      lf_lifted ? Vector3d(lf_push - Vector3d(0.0, 0.0, 0.25 * s.model->total_mass() * 9.81)) : lf_push;
  host.Add({"estimator", "estimator", params, "<test>", ""});
  host.Start();
  msg::ObjectState os{};
  EXPECT_TRUE(testkit::WaitUntil([&] { return imu_pub.MatchedSubscriptions() > 0 && js_pub.MatchedSubscriptions() > 0; }));
  msg::Imu imu{};
  msg::JointState js{};
  uint64_t k = 0;
  EXPECT_TRUE(testkit::WaitUntil([&] {
    FillSensors(s, ee_force, k++, imu, js, lf_force);
    js_pub.Publish(js);
    imu_pub.Publish(imu);
    return obj_sub.Latest(os) && done(os);
  }, std::chrono::seconds(60), std::chrono::milliseconds(2)));
  host.RequestStop();
  host.Join();
  EXPECT_FALSE(host.AnyFailed());
  return os;
}

// Two doors of a world file, each with its own pusher: the end effector moves only the tall door, the left-front
// foot only the low one. Entries carry the doors' indices in the world file (= the scenario's object ids).
TEST(EstimatorComponent, EveryWorldDoorFollowsItsOwnPusher) {
  const Standing s = MakeStanding();
  const std::string world = WriteTwoDoorWorld(s, "two_doors");
  auto check_entries = [](const msg::ObjectState& os) {
    ASSERT_EQ(os.count(), 2u);
    EXPECT_EQ(os.objects()[0].id(), 1u);
    EXPECT_STREQ(os.objects()[0].name().data(), "tall");
    EXPECT_EQ(os.objects()[1].id(), 2u);
    EXPECT_STREQ(os.objects()[1].name().data(), "low");
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(os.objects()[i].kind(), msg::OBJECT_KIND_DOOR);
      EXPECT_TRUE(os.objects()[i].estimated());
    }
  };
  // The arm pushes the tall door (+x, robot on its -y_O side: the planner-convention angle decreases).
  const msg::ObjectState arm = RunTwoDoors(world, Vector3d(-20.0, 0.0, 0.0), Vector3d::Zero(),
                                           [](const msg::ObjectState& os) {
                                             return os.count() == 2 && os.objects()[0].q()[0] < -0.01;
                                           });
  check_entries(arm);
  EXPECT_LT(arm.objects()[0].v()[0], 0.0);
  EXPECT_NEAR(arm.objects()[1].q()[0], 0.0, 1e-9);  // the standing foot's vertical force does not push the panel
  // The lifted left-front foot pushes the low door (+x, robot on its +y_O side: the angle increases).
  const msg::ObjectState foot = RunTwoDoors(world, Vector3d::Zero(), Vector3d(-20.0, 0.0, 0.0),
                                            [](const msg::ObjectState& os) {
                                              return os.count() == 2 && os.objects()[1].q()[0] > 0.01;
                                            }, true);
  check_entries(foot);
  EXPECT_GT(foot.objects()[1].v()[0], 0.0);
  EXPECT_EQ(foot.objects()[0].q()[0], 0.0);
  std::remove(world.c_str());
}

TEST(EstimatorComponent, GroundTruthIsRepublished) {
  testkit::ShmGuard shm;
  Participant test_side("test", testkit::IsolatedTransport());
  Publisher<msg::RobotState> truth_pub(test_side, "/alma/sim/truth/robot", QosProfile::kState);
  Subscription<msg::RobotState> state_sub(test_side, "/alma/robot_state", QosProfile::kState);
  Participant host_side("host", testkit::IsolatedTransport());
  ComponentHost host(host_side);
  host.Add({"estimator", "estimator", YAML::Load("use_ground_truth: true"), "<test>", ""});
  host.Start();
  ASSERT_TRUE(testkit::WaitUntil([&] { return truth_pub.MatchedSubscriptions() > 0; }));
  msg::RobotState truth{};
  truth.base_position() = {1.0, 2.0, 0.5};
  truth.base_orientation() = {0.0, 0.0, 0.0, 1.0};
  truth.valid(true);
  uint64_t k = 0;
  msg::RobotState rs{};
  ASSERT_TRUE(testkit::WaitUntil([&] {
    FillHeader(truth.header(), 1000ull * k, k, "world");
    ++k;
    truth_pub.Publish(truth);
    return state_sub.Latest(rs) && rs.valid();
  }));
  EXPECT_EQ(rs.base_position()[0], 1.0);
  EXPECT_EQ(rs.base_position()[1], 2.0);
  EXPECT_EQ(rs.base_position()[2], 0.5);
  host.RequestStop();
  host.Join();
  EXPECT_FALSE(host.AnyFailed());
}

TEST(EstimatorComponent, BadParametersFailConfigure) {
  Participant p("host", testkit::IsolatedTransport());
  ComponentHost host(p);
  Component& c = host.Add({"estimator", "estimator", YAML::Node(), "<test>", ""});
  EXPECT_FALSE(c.Configure(YAML::Load("urdf: /no/such/robot.urdf"), "<test>"));
  EXPECT_NE(c.LastError().find("/no/such/robot.urdf"), std::string::npos) << c.LastError();
  EXPECT_FALSE(c.Configure(YAML::Load("contact: [1, 1, 1]"), "<test>"));
  EXPECT_NE(c.LastError().find("contact"), std::string::npos) << c.LastError();
  EXPECT_FALSE(c.Configure(YAML::Load("contact_source: magic"), "<test>"));
  EXPECT_FALSE(c.Configure(YAML::Load("world: " + std::string(ALMA_SOURCE_DIR) + "/config/worlds/alma_c_stand.yaml"),
                           "<test>"));
  EXPECT_NE(c.LastError().find("no door"), std::string::npos) << c.LastError();
  EXPECT_TRUE(c.Configure(YAML::Load("rate_hz: 1000"), "<test>"));
  c.Shutdown();
}

TEST(EstimatorComponent, BadManipulationFrameAndDoorParametersFailConfigure) {
  Participant p("host", testkit::IsolatedTransport());
  ComponentHost host(p);
  Component& c = host.Add({"estimator", "estimator", YAML::Node(), "<test>", ""});
  EXPECT_FALSE(c.Configure(YAML::Load("manipulation_frames: [ARM_EE, NO_SUCH_FRAME]"), "<test>"));
  EXPECT_NE(c.LastError().find("manipulation_frames"), std::string::npos) << c.LastError();
  EXPECT_NE(c.LastError().find("NO_SUCH_FRAME"), std::string::npos) << c.LastError();
  EXPECT_FALSE(c.Configure(YAML::Load("manipulation_frames: [ARM_EE, LF_FOOT]\ncontact_gaps: [0.045]"), "<test>"));
  EXPECT_NE(c.LastError().find("contact_gaps"), std::string::npos) << c.LastError();
  EXPECT_NE(c.LastError().find("ARM_EE, LF_FOOT"), std::string::npos) << c.LastError();
  EXPECT_FALSE(c.Configure(YAML::Load("manipulation_frames: [ARM_EE, LF_FOOT]\ncontact_radii: [0.025, 0.03, 0.1]"),
                           "<test>"));
  EXPECT_NE(c.LastError().find("contact_radii"), std::string::npos) << c.LastError();
  EXPECT_FALSE(c.Configure(YAML::Load("manipulation_frames: [ARM_EE]\ncontact_radii: [-0.1]"), "<test>"));
  EXPECT_NE(c.LastError().find("contact_radii"), std::string::npos) << c.LastError();
  const std::string world = WriteTwoDoorWorld(MakeStanding(), "bad_params");
  YAML::Node unknown_door = YAML::Load("doors: [tall, garage]");
  unknown_door["world"] = world;
  EXPECT_FALSE(c.Configure(unknown_door, "<test>"));
  EXPECT_NE(c.LastError().find("'doors'"), std::string::npos) << c.LastError();
  EXPECT_NE(c.LastError().find("garage"), std::string::npos) << c.LastError();
  EXPECT_NE(c.LastError().find("tall, low"), std::string::npos) << c.LastError();  // the doors there are
  EXPECT_FALSE(c.Configure(YAML::Load("doors: [tall]"), "<test>"));  // no world
  EXPECT_NE(c.LastError().find("needs 'world'"), std::string::npos) << c.LastError();
  YAML::Node one_door = YAML::Load("doors: [low]\nmanipulation_frames: [ARM_EE, ARM_ELBOW, LF_FOOT]");
  one_door["world"] = world;
  EXPECT_TRUE(c.Configure(one_door, "<test>")) << c.LastError();
  c.Shutdown();
  std::remove(world.c_str());
}

}  // namespace
}  // namespace alma::estimator
