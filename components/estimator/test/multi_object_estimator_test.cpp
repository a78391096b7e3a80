// Several manipulation frames (arm frames and feet) in StateEstimator, and MultiObjectEstimator's attribution of
// their contacts to several doors (thesis 3.5; generalized force of each contact (2.18)).
#include "alma/estimator/multi_object_estimator.hpp"
#include "alma/estimator/state_estimator.hpp"
#include "alma/model/algorithms.hpp"
#include "alma/testing/allocation_counter.hpp"

#include "arm_jacobians.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

namespace alma::estimator {
namespace {

using Eigen::Vector3d;
using FrameGate = MultiObjectEstimator::FrameGate;

const std::array<bool, 4> kAllStance{{true, true, true, true}};

std::shared_ptr<const model::Model> AlmaC() {
  static const auto m = std::make_shared<const model::Model>(
      model::Model::FromUrdfFile(std::string(ALMA_SOURCE_DIR) + "/config/robot/alma_c.urdf",
                                 model::ModelOptions::AlmaC()));
  return m;
}

/// ALMA C at rest on flat ground (feet at z = 0, base x/y = (0.2, -0.1), identity orientation), each foot carrying
/// 100 N; `arm` sets the arm joints 12..17. Joint torques are static, tau = g - sum J^T f (2.3); Push() adds a force.
class Pose {
 public:
  explicit Pose(const Eigen::Matrix<double, 6, 1>& arm) : m_(*AlmaC()), d_(m_) {
    for (int leg = 0; leg < 4; ++leg) {
      joints.q[3 * leg + 1] = leg < 2 ? 0.6 : -0.6;
      joints.q[3 * leg + 2] = leg < 2 ? -1.2 : 1.2;
    }
    joints.q.segment<6>(12) = arm;
    q_ = m_.Neutral();
    q_.segment<18>(7) = joints.q;
    model::ForwardKinematics(m_, d_, q_);
    double lowest = 1e9;
    for (const char* f : {"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"}) {
      lowest = std::min(lowest, d_.frame_position[m_.FrameIndex(f)].z());
    }
    q_.segment<3>(0) = Vector3d(0.2, -0.1, -lowest);
    joints.tau = model::Gravity(m_, d_, q_).tail<18>();
    model::ForwardKinematics(m_, d_, q_);
    for (const char* f : {"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"}) Push(f, Vector3d(0, 0, 100));
  }
  /// The standing pose of the component tests: shoulder straight up, elbow flexed 2 rad, wrist 0.6 rad.
  static Eigen::Matrix<double, 6, 1> ForwardArm() {
    Eigen::Matrix<double, 6, 1> a;
    a << 0.0, 0.0, 2.0, 0.0, 0.6, 0.0;
    return a;
  }
  /// Upper arm straight up, forearm folded back over the base: the elbow is the arm's front-most point.
  static Eigen::Matrix<double, 6, 1> FoldedArm() {
    Eigen::Matrix<double, 6, 1> a;
    a << 0.0, 0.0, -2.2, 0.0, 0.6, 0.0;
    return a;
  }
  /// A force f (on the robot, in I) at a frame: tau_j -= J_j^T f.
  void Push(const std::string& frame, const Vector3d& f) {
    joints.tau -= LinearJacobian(frame).rightCols<18>().transpose() * f;
  }
  Eigen::Matrix<double, 3, Eigen::Dynamic> LinearJacobian(const std::string& frame) const {
    Eigen::Matrix<double, 6, Eigen::Dynamic> J = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, m_.nv());
    model::FrameJacobian(m_, d_, m_.FrameIndex(frame), J);
    return J.topRows<3>();
  }
  Vector3d Position(const std::string& frame) const { return d_.frame_position[m_.FrameIndex(frame)]; }
  Vector3d base() const { return q_.head<3>(); }

  JointSample joints;
  ImuSample imu;  ///< level and at rest

 private:
  const model::Model& m_;
  model::Data<double> d_;
  Eigen::VectorXd q_;
};

EstimatorParameters Parameters(std::vector<std::string> frames) {
  EstimatorParameters ep;
  ep.initial_base_x = 0.2;  // the truth's base x/y (not observable)
  ep.initial_base_y = -0.1;
  ep.manipulation_frames = std::move(frames);
  return ep;
}

/// A planner-convention door (robot on its +y_O side) whose panel faces -x with its robot-side surface through
/// `point`, 0.45 m from the hinge along the 0.9 m panel.
planner::DoorParameters DoorFacingTheRobotAt(const Vector3d& point) {
  planner::DoorParameters d;
  d.yaw = M_PI / 2;  // x_O = +y, y_O = -x
  d.thickness = 0.04;
  d.hinge_position = Vector3d(point.x() + 0.5 * d.thickness, point.y() - 0.45, 0.0);
  d.width = 0.9;
  d.height = 2.0;
  d.mass = 20.0;
  d.stiffness = 0.0;
  d.damping = 2.0;
  return d;
}

std::unique_ptr<ObjectEstimator> Door(const planner::DoorParameters& d) {
  auto door = std::make_unique<ObjectEstimator>(planner::MakeDoor(d), 0.0025);
  ObjectEstimator::Vector zero = ObjectEstimator::Vector::Zero(1);
  door->Reset(zero, zero);
  return door;
}

TEST(StateEstimator, EveryManipulationFrameGetsItsPositionVelocityAndForce) {
  Pose pose(Pose::ForwardArm());
  const Vector3d ee_force(-30.0, 5.0, 8.0), foot_force(-15.0, 4.0, 0.0);
  pose.Push("ARM_EE", ee_force);
  pose.Push("LF_FOOT", foot_force);  // a foot pushing something in front while it stands
  StateEstimator est(AlmaC(), Parameters({"ARM_EE", "LF_FOOT", "ARM_ELBOW"}));
  ASSERT_EQ(est.manipulation_count(), 3);
  EXPECT_EQ(est.manipulation_kind(0), ManipulationFrameKind::kArm);
  EXPECT_EQ(est.manipulation_kind(1), ManipulationFrameKind::kFoot);
  EXPECT_EQ(est.manipulation_kind(2), ManipulationFrameKind::kArm);
  EXPECT_EQ(est.manipulation_frame_name(2), "ARM_ELBOW");
  for (int k = 0; k < 5; ++k) ASSERT_EQ(est.Update(pose.imu, pose.joints, kAllStance), EstimatorStatus::kOk);
  const EstimatedState& s = est.state();
  ASSERT_EQ(s.manipulation_count, 3);
  const ManipulationContact& ee = s.manipulation[0];
  EXPECT_LT((ee.force - ee_force).norm(), 1e-6);
  EXPECT_LT((ee.position - pose.Position("ARM_EE")).norm(), 1e-6);
  EXPECT_LT(ee.velocity.norm(), 1e-6);
  EXPECT_TRUE(ee.contact);
  // The foot: the force on the robot, the same convention as the arm's (its leg's J^-T (g - tau)).
  const ManipulationContact& foot = s.manipulation[1];
  EXPECT_LT((foot.force - (foot_force + Vector3d(0, 0, 100))).norm(), 1e-6) << foot.force.transpose();
  EXPECT_EQ(foot.force, s.contact_force[0]);
  EXPECT_LT((foot.position - pose.Position("LF_FOOT")).norm(), 1e-6);
  EXPECT_LT(foot.velocity.norm(), 1e-6);
  EXPECT_TRUE(foot.contact);
  EXPECT_LT((s.manipulation[2].position - pose.Position("ARM_ELBOW")).norm(), 1e-6);
  // The single-frame fields are the first frame's.
  EXPECT_EQ(s.manipulation_force, ee.force);
  EXPECT_EQ(s.manipulation_position, ee.position);
  EXPECT_TRUE(s.manipulation_contact);
}

// A push on the elbow: only joints 12, 13 carry it. The elbow's least squares finds the force; the end effector's
// cannot explain the torque (it would need wrist torques).
TEST(StateEstimator, ElbowPushIsFoundAtTheElbow) {
  Pose pose(Pose::ForwardArm());
  const Vector3d f(-20.0, 0.0, 0.0);  // the door pushes the elbow back
  const Eigen::Matrix<double, 6, 1> tau_ext = -pose.LinearJacobian("ARM_ELBOW").middleCols<6>(18).transpose() * f;
  pose.Push("ARM_ELBOW", f);
  StateEstimator est(AlmaC(), Parameters({"ARM_EE", "ARM_ELBOW"}));
  for (int k = 0; k < 5; ++k) ASSERT_EQ(est.Update(pose.imu, pose.joints, kAllStance), EstimatorStatus::kOk);
  const EstimatedState& s = est.state();
  EXPECT_LT((s.manipulation[1].force - f).norm(), 1e-6) << s.manipulation[1].force.transpose();
  EXPECT_TRUE(s.manipulation[1].contact);
  const Eigen::Matrix<double, 6, 1> ee_explained =
      -pose.LinearJacobian("ARM_EE").middleCols<6>(18).transpose() * s.manipulation[0].force;
  EXPECT_GT((ee_explained - tau_ext).norm(), 0.1 * tau_ext.norm());  // 15 % unexplained in this pose
}

TEST(StateEstimator, RejectsUnknownAndNonContactManipulationFrames) {
  auto message = [](const EstimatorParameters& ep) {
    try {
      StateEstimator est(AlmaC(), ep);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  std::string m = message(Parameters({"ARM_EE", "NO_SUCH_FRAME"}));
  EXPECT_NE(m.find("'manipulation_frames'"), std::string::npos) << m;
  EXPECT_NE(m.find("NO_SUCH_FRAME"), std::string::npos) << m;
  m = message(Parameters({"LF_SHANK"}));  // a leg link, not its foot
  EXPECT_NE(m.find("LF_SHANK"), std::string::npos) << m;
  EXPECT_NE(m.find("neither an arm frame"), std::string::npos) << m;
  m = message(Parameters({"base"}));
  EXPECT_NE(m.find("neither an arm frame"), std::string::npos) << m;
  m = message(Parameters({"ARM_EE", "ARM_EE"}));
  EXPECT_NE(m.find("twice"), std::string::npos) << m;
  m = message(Parameters(std::vector<std::string>(9, "ARM_EE")));
  EXPECT_NE(m.find("at most 8"), std::string::npos) << m;
  EstimatorParameters legacy;
  legacy.manipulation_frame = "NO_SUCH_FRAME";
  m = message(legacy);
  EXPECT_NE(m.find("'manipulation_frame'"), std::string::npos) << m;
  legacy.manipulation_frame = "";  // none
  StateEstimator none(AlmaC(), legacy);
  EXPECT_EQ(none.manipulation_count(), 0);
}

TEST(StateEstimator, UpdateWithSeveralFramesDoesNotAllocate) {
  for (const double observer_gain : {0.0, 50.0}) {
    EstimatorParameters ep = Parameters({"ARM_EE", "ARM_ELBOW", "LF_FOOT", "RH_FOOT"});
    ep.manipulation_observer_gain = observer_gain;
    StateEstimator est(AlmaC(), ep);
    const Pose pose(Pose::ForwardArm());
    ASSERT_EQ(est.Update(pose.imu, pose.joints, kAllStance, 0.001), EstimatorStatus::kOk);
    ASSERT_EQ(est.Update(pose.imu, pose.joints, kAllStance, 0.001), EstimatorStatus::kOk);
    alma::testing::StartCountingAllocations();
    for (int k = 0; k < 100; ++k) est.Update(pose.imu, pose.joints, kAllStance, 0.001);
    EXPECT_EQ(alma::testing::StopCountingAllocations(), 0u) << "observer gain " << observer_gain;
  }
}

// ARM_EE and ARM_ELBOW both configured, the elbow pushing a door with the end effector folded back behind the
// panel, within its (wide) gate: the nearer elbow alone acts, exactly as a door pushed by the elbow contact only.
TEST(MultiObjectEstimator, ElbowPushIsAttributedToTheElbow) {
  Pose pose(Pose::FoldedArm());
  const Vector3d elbow = pose.Position("ARM_ELBOW"), ee = pose.Position("ARM_EE");
  ASSERT_LT(ee.x(), elbow.x() - 0.1) << "the end effector should be behind the elbow";
  pose.Push("ARM_ELBOW", Vector3d(-20.0, 0.0, 0.0));
  StateEstimator est(AlmaC(), Parameters({"ARM_EE", "ARM_ELBOW"}));
  const planner::DoorParameters d = DoorFacingTheRobotAt(elbow);
  MultiObjectEstimator doors({{ManipulationFrameKind::kArm, 0.6}, {ManipulationFrameKind::kArm, 0.045}});
  doors.AddObject(Door(d));
  auto reference = Door(d);  // pushed by the true force
  reference->SetContactGate(0.045);
  auto min_norm = Door(d);   // pushed by the frame's minimum-norm force, as before the ForceEquation
  min_norm->SetContactGate(0.045);
  for (int k = 0; k < 100; ++k) {
    ASSERT_EQ(est.Update(pose.imu, pose.joints, kAllStance), EstimatorStatus::kOk);
    const EstimatedState& s = est.state();
    ASSERT_TRUE(s.manipulation[0].contact);  // the end effector's force explains the torque too (badly)
    const planner::ContactKinematics at_ee{s.manipulation[0].position, s.manipulation[0].velocity,
                                           s.manipulation[0].force};
    ASSERT_LT(doors.object(0).ContactGap(at_ee), 0.6);  // in the end effector's gate too
    ASSERT_TRUE(s.manipulation[1].force_equation.valid);
    ASSERT_EQ(doors.Step(s.manipulation.data(), s.manipulation_count), EstimatorStatus::kOk);
    EXPECT_EQ(doors.ActingFrames(0), 1u << 1) << "step " << k;
    planner::ContactKinematics c{s.manipulation[1].position, s.manipulation[1].velocity, s.manipulation[1].force};
    ASSERT_EQ(min_norm->Step(&c, 1), EstimatorStatus::kOk);
    c.force = Vector3d(-20.0, 0.0, 0.0);
    ASSERT_EQ(reference->Step(&c, 1), EstimatorStatus::kOk);
  }
  EXPECT_GT(doors.object(0).q()[0], 0.02);
  // Within 0.1 %: the estimate pushes along the turning panel's normal, the reference along -x.
  EXPECT_NEAR(doors.object(0).q()[0], reference->q()[0], 1e-3 * reference->q()[0]);
  EXPECT_NEAR(doors.object(0).v()[0], reference->v()[0], 1e-3 * reference->v()[0]);
  // In this pose the shoulder sees -x (the minimum-norm force is the push; ObjectEstimator's elbow test has one
  // where it is not).
  EXPECT_NEAR(min_norm->v()[0], reference->v()[0], 1e-6);
}

// End-effector and elbow push one door at once (fig. 3.12 (c)): each frame's own force estimate explains the
// whole arm torque, so taking either alone would misread the push; solved together, the door follows a reference
// pushed by both true forces.
TEST(MultiObjectEstimator, TwoArmFramesPushingTogetherShareTheTorque) {
  const Vector3d ee(0.7 - 0.02, 0.1, 0.6), elbow(0.7 - 0.04, 0.1, 1.0);
  const planner::DoorParameters d = DoorFacingTheRobotAt(Vector3d(0.7, 0.1, 0.8));
  MultiObjectEstimator doors({{ManipulationFrameKind::kArm, 0.045}, {ManipulationFrameKind::kArm, 0.065}});
  doors.AddObject(Door(d));
  auto reference = Door(d);
  reference->SetContactGate(0.07);
  const Eigen::Matrix<double, 3, 6> Jee = test_jacobians::EndEffector(), Jel = test_jacobians::Elbow();
  const Vector3d f_ee(-12.0, 0.0, 0.0), f_el(-7.0, 0.0, 0.0);  // on the robot: the panel faces -x
  ASSERT_TRUE(SeesEveryDirection({Jee, Eigen::Matrix<double, 6, 1>::Zero(), true}));
  const Eigen::Matrix<double, 6, 1> tau = Jee.transpose() * f_ee + Jel.transpose() * f_el;
  std::array<ManipulationContact, 2> frames;
  const Eigen::Matrix<double, 3, 6>* J[2] = {&Jee, &Jel};
  const Vector3d at[2] = {ee, elbow};
  for (int k = 0; k < 2; ++k) {
    frames[k].position = at[k];
    frames[k].force = (*J[k] * J[k]->transpose() + 1e-9 * Eigen::Matrix3d::Identity()).ldlt().solve(*J[k] * tau);
    frames[k].contact = true;
    frames[k].force_equation = {*J[k], tau, true};
  }
  for (int k = 0; k < 50; ++k) {
    ASSERT_EQ(doors.Step(frames.data(), 2), EstimatorStatus::kOk);
    EXPECT_EQ(doors.ActingFrames(0), 3u) << "step " << k;
    const std::array<planner::ContactKinematics, 2> truth{{{ee, Vector3d::Zero(), f_ee}, {elbow, Vector3d::Zero(), f_el}}};
    ASSERT_EQ(reference->Step(truth.data(), 2), EstimatorStatus::kOk);
  }
  EXPECT_GT(reference->q()[0], 0.005);
  EXPECT_NEAR(doors.object(0).q()[0], reference->q()[0], 1e-3 * reference->q()[0]);
}

/// Synthetic contact of one frame.
ManipulationContact At(const Vector3d& position, const Vector3d& force) {
  ManipulationContact c;
  c.position = position;
  c.force = force;
  c.contact = force.norm() > 5.0;
  return c;
}

// Two doors: the end effector pushes door 0, the left-front foot door 1, the elbow is near door 1 too (within its
// gate, but farther from door 1 than the end effector from door 0). Each door moves under its own pusher only.
TEST(MultiObjectEstimator, EachDoorFollowsItsOwnPusher) {
  const planner::DoorParameters tall = DoorFacingTheRobotAt(Vector3d(0.7, 0.0, 0.8));
  const planner::DoorParameters low = DoorFacingTheRobotAt(Vector3d(0.45, 1.5, 0.1));
  MultiObjectEstimator doors({{ManipulationFrameKind::kArm, 0.045},
                              {ManipulationFrameKind::kArm, 0.045},
                              {ManipulationFrameKind::kFoot, 0.05}});
  doors.AddObject(Door(tall));
  doors.AddObject(Door(low));
  const Vector3d push(-20.0, 0.0, 0.0);  // on the robot: the panels face -x
  std::array<ManipulationContact, 3> frames{{At(Vector3d(0.7 - 0.01, 0.0, 0.8), push),       // EE, 1 cm off door 0
                                             At(Vector3d(0.45 - 0.03, 1.4, 0.3), push),      // elbow, 3 cm off door 1
                                             At(Vector3d(0.45, 1.6, 0.1), Vector3d::Zero())}};  // foot, idle
  for (int k = 0; k < 20; ++k) ASSERT_EQ(doors.Step(frames.data(), 3), EstimatorStatus::kOk);
  EXPECT_EQ(doors.ActingFrames(0), 1u << 0);
  EXPECT_EQ(doors.ActingFrames(1), 0u) << "the elbow shares the arm's torque with the end effector";
  EXPECT_GT(doors.object(0).v()[0], 0.0);
  EXPECT_EQ(doors.object(1).q()[0], 0.0);
  EXPECT_EQ(doors.object(1).v()[0], 0.0);
  // Now the arm idles (the elbow far from both doors) and the foot pushes door 1.
  MultiObjectEstimator second({{ManipulationFrameKind::kArm, 0.045},
                               {ManipulationFrameKind::kArm, 0.045},
                               {ManipulationFrameKind::kFoot, 0.05}});
  second.AddObject(Door(tall));
  second.AddObject(Door(low));
  frames[0].force.setZero();
  frames[0].contact = false;
  frames[1] = At(Vector3d(0.2, 0.0, 0.5), push);  // the elbow far from both
  frames[2] = At(Vector3d(0.45, 1.6, 0.1), Vector3d(-20.0, 0.0, 100.0));  // standing and pushing
  for (int k = 0; k < 20; ++k) ASSERT_EQ(second.Step(frames.data(), 3), EstimatorStatus::kOk);
  EXPECT_EQ(second.ActingFrames(0), 0u);
  EXPECT_EQ(second.ActingFrames(1), 1u << 2);
  EXPECT_EQ(second.object(0).q()[0], 0.0);
  EXPECT_GT(second.object(1).v()[0], 0.0);
  // The nearest arm frame is the contact; below its force threshold no arm frame acts (not the farther elbow).
  frames[0] = At(Vector3d(0.7 - 0.005, 0.0, 0.8), Vector3d(-1.0, 0.0, 0.0));  // nearest, light touch
  frames[1] = At(Vector3d(0.7 - 0.03, 0.0, 1.0), push);                        // also on door 0, farther
  ASSERT_EQ(second.Step(frames.data(), 3), EstimatorStatus::kOk);
  EXPECT_EQ(second.ActingFrames(0), 0u);
}

// A stance foot carries the ground's force, whose friction part its leg cannot tell from a push: it does not push
// the door. Its sphere still bounds the door: a spring door that closes on it is held where the foot is, and a
// kick whose force the leg misses still opens the door to the foot.
TEST(MultiObjectEstimator, StanceFootHoldsTheDoorButDoesNotPushIt) {
  planner::DoorParameters low = DoorFacingTheRobotAt(Vector3d(0.45, 0.0, 0.1));
  low.stiffness = 20.0;
  low.rest_angle = -0.2;  // the spring closes the door towards the robot
  const double radius = 0.03;
  auto make = [&](double sphere) {
    auto doors = std::make_unique<MultiObjectEstimator>(std::vector<FrameGate>{
        {ManipulationFrameKind::kArm, 0.045, 0.025}, {ManipulationFrameKind::kFoot, 0.05, sphere}});
    doors->AddObject(Door(low));
    return doors;
  };
  // The foot stands touching the closed panel (centre one radius off it) with ground friction along the normal.
  std::array<ManipulationContact, 2> frames{{At(Vector3d(0.0, 0.0, 0.8), Vector3d::Zero()),
                                             At(Vector3d(0.45 - radius, 0.0, 0.1), Vector3d(-20.0, 0.0, 150.0))}};
  frames[1].ground_contact = true;
  auto held = make(radius), unbounded = make(-1.0);
  for (int k = 0; k < 400; ++k) {
    ASSERT_EQ(held->Step(frames.data(), 2), EstimatorStatus::kOk);
    ASSERT_EQ(unbounded->Step(frames.data(), 2), EstimatorStatus::kOk);
  }
  EXPECT_EQ(held->ActingFrames(0), 0u) << "a stance foot does not push";
  EXPECT_EQ(held->BoundingFrames(0), 1u << 1) << "it holds the spring door";
  EXPECT_NEAR(held->object(0).q()[0], 0.0, 1e-6);
  EXPECT_LT(unbounded->object(0).q()[0], -0.05) << "without the bound the spring closes the door through the foot";
  // The foot swings 5 mm into the panel and its leg reads no force: the door opens until it touches the foot.
  frames[1] = At(Vector3d(0.45 - radius + 0.005, 0.0, 0.15), Vector3d::Zero());
  ASSERT_EQ(held->Step(frames.data(), 2), EstimatorStatus::kOk);
  const planner::ContactKinematics foot{frames[1].position, Vector3d::Zero(), Vector3d::Zero()};
  EXPECT_NEAR(held->object(0).ContactGap(foot), radius, 1e-6);
  EXPECT_GT(held->object(0).q()[0], 0.005 / 0.45 * 0.9);
  // The same foot off the ground pushes with its force.
  frames[1] = At(Vector3d(0.45 - radius, 0.0, 0.15), Vector3d(-20.0, 0.0, 0.0));
  auto pushed = make(radius);
  ASSERT_EQ(pushed->Step(frames.data(), 2), EstimatorStatus::kOk);
  EXPECT_EQ(pushed->ActingFrames(0), 1u << 1);
  EXPECT_THROW(MultiObjectEstimator({{ManipulationFrameKind::kFoot, 0.05, std::numeric_limits<double>::infinity()}}),
               std::invalid_argument);
}

TEST(MultiObjectEstimator, PerContactGatesAndBadInput) {
  const planner::DoorParameters d = DoorFacingTheRobotAt(Vector3d(0.7, 0.0, 0.8));
  auto door = Door(d);
  planner::ContactKinematics c{Vector3d(0.7 - 0.02, 0.0, 0.8), Vector3d::Zero(), Vector3d(-20.0, 0.0, 0.0)};
  EXPECT_NEAR(door->ContactGap(c), 0.02, 1e-12);
  planner::ContactKinematics beyond = c;
  beyond.position.x() = 0.8;  // past the panel's mid-plane
  EXPECT_EQ(door->ContactGap(beyond), std::numeric_limits<double>::infinity());
  beyond.position = Vector3d(0.68, 0.6, 0.8);  // beside the panel's free edge
  EXPECT_EQ(door->ContactGap(beyond), std::numeric_limits<double>::infinity());
  const double tight = 0.01, loose = 0.03;
  ASSERT_EQ(door->Step(&c, 1, 0.0, &tight), EstimatorStatus::kOk);
  EXPECT_FALSE(door->ContactActed(0));
  ASSERT_EQ(door->Step(&c, 1, 0.0, &loose), EstimatorStatus::kOk);
  EXPECT_TRUE(door->ContactActed(0));

  EXPECT_THROW(MultiObjectEstimator({{ManipulationFrameKind::kArm, -1.0}}), std::invalid_argument);
  EXPECT_THROW(MultiObjectEstimator(std::vector<FrameGate>(9)), std::invalid_argument);
  MultiObjectEstimator doors({{ManipulationFrameKind::kArm, 0.045}, {ManipulationFrameKind::kFoot, 0.05}});
  EXPECT_THROW(doors.AddObject(nullptr), std::invalid_argument);
  for (int i = 0; i < MultiObjectEstimator::kMaxObjects; ++i) doors.AddObject(Door(d));
  EXPECT_THROW(doors.AddObject(Door(d)), std::invalid_argument);
  std::array<ManipulationContact, 2> frames{{At(c.position, c.force), At(Vector3d(0, 0, 0), Vector3d(0, 0, 100))}};
  EXPECT_EQ(doors.Step(frames.data(), 1), EstimatorStatus::kBadInput);  // not one contact per frame
  frames[1].position.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(doors.Step(frames.data(), 2), EstimatorStatus::kBadInput);
  EXPECT_EQ(doors.object(0).q()[0], 0.0);
}

TEST(MultiObjectEstimator, StepDoesNotAllocate) {
  MultiObjectEstimator doors({{ManipulationFrameKind::kArm, 0.045, 0.025},  // inside door 0: bounds it
                              {ManipulationFrameKind::kArm, 0.045},
                              {ManipulationFrameKind::kFoot, 0.05}});
  doors.AddObject(Door(DoorFacingTheRobotAt(Vector3d(0.7, 0.0, 0.8))));
  doors.AddObject(Door(DoorFacingTheRobotAt(Vector3d(0.45, 1.5, 0.1))));
  const Vector3d push(-20.0, 0.0, 0.0);
  const std::array<ManipulationContact, 3> frames{
      {At(Vector3d(0.69, 0.0, 0.8), push), At(Vector3d(0.42, 1.4, 0.3), push), At(Vector3d(0.45, 1.6, 0.1), push)}};
  ASSERT_EQ(doors.Step(frames.data(), 3), EstimatorStatus::kOk);
  EXPECT_EQ(doors.BoundingFrames(0), 1u << 0);  // the end effector's sphere was 1.5 cm inside door 0
  alma::testing::StartCountingAllocations();
  for (int k = 0; k < 100; ++k) doors.Step(frames.data(), 3);
  EXPECT_EQ(alma::testing::StopCountingAllocations(), 0u);
  EXPECT_NE(doors.ActingFrames(1), 0u);  // the foot
}

}  // namespace
}  // namespace alma::estimator
