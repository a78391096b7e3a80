// World tests: pendulum period, door step response, door vs the planner's door ODE, ALMA C standing under PD,
// determinism, sensors, bad world files.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <filesystem>
#include <fstream>

#include <LinearMath/btAlignedAllocator.h>

#include "alma/sim/world.hpp"

// Heap allocation counter for the real-time test (counts only while armed): operator new and Bullet's aligned
// allocator (btAlignedAlloc goes to malloc, not to operator new).
namespace {
std::atomic<bool> g_count_allocs{false};
std::atomic<long> g_allocs{0}, g_bt_allocs{0};
void* CountingBtAlloc(size_t n) {
  if (g_count_allocs.load(std::memory_order_relaxed)) g_bt_allocs.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n);
}
void CountingBtFree(void* p) { std::free(p); }
const bool g_bt_alloc_installed = [] {
  btAlignedAllocSetCustom(&CountingBtAlloc, &CountingBtFree);
  return true;
}();
}  // namespace
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  if (g_count_allocs.load(std::memory_order_relaxed)) g_allocs.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace alma::sim {
namespace {

const std::string kSrc = ALMA_SOURCE_DIR;
const std::string kData = kSrc + "/sim/world/test/data";
const std::string kAlmaUrdf = kSrc + "/config/robot/alma_c.urdf";

std::string PendulumWorld(double theta0) {
  return "world: {dt: 0.001, seed: 3}\nground: {enabled: false}\n"
         "robot: {urdf: pendulum.urdf, floating_base: false, initial_joints: {hinge: " +
         std::to_string(theta0) + "}}\n";
}

// Complete elliptic integral of the first kind by the arithmetic-geometric mean.
double EllipticK(double k) {
  double a = 1.0, b = std::sqrt(1.0 - k * k);
  for (int i = 0; i < 30; ++i) {
    const double an = 0.5 * (a + b);
    b = std::sqrt(a * b);
    a = an;
  }
  return M_PI / (2.0 * a);
}

TEST(World, PendulumPeriodMatchesAnalytic) {
  const double theta0 = 0.3;
  World w(ParseWorldConfig(PendulumWorld(theta0), "pendulum-world", kData));
  ASSERT_EQ(w.nj(), 1);
  const double m = 1.2, l = 0.5, I = 0.04 + m * l * l;
  // Exact period of the finite-amplitude compound pendulum: T = 4 sqrt(I / (m g l)) K(sin(theta0 / 2)).
  const double T_ref = 4.0 * std::sqrt(I / (m * 9.81 * l)) * EllipticK(std::sin(theta0 / 2.0));
  std::vector<double> crossings;  // downward zero crossings of theta (interpolated)
  double prev = w.EncoderQ()[0];
  for (int k = 0; k < 12000; ++k) {
    w.Step();
    const double th = w.EncoderQ()[0];
    if (prev > 0.0 && th <= 0.0) crossings.push_back(w.Time() - w.Config().dt * th / (th - prev));
    prev = th;
  }
  ASSERT_GE(crossings.size(), 5u);
  const double T = (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
  EXPECT_NEAR(T, T_ref, 1e-3 * T_ref) << "T = " << T << " analytic " << T_ref;
  // Energy-conserving: amplitude is kept (no damping in the URDF, no Bullet damping).
  double max_th = 0.0;
  for (int k = 0; k < 2000; ++k) {
    w.Step();
    max_th = std::max(max_th, std::abs(w.EncoderQ()[0]));
  }
  EXPECT_NEAR(max_th, theta0, 2e-3);
}

// Joint damping, Coulomb friction and limits from the URDF <dynamics>/<limit>, each switched on alone.
TEST(World, JointDampingFrictionAndLimits) {
  const double m = 1.2, l = 0.5, I = 0.04 + m * l * l, mgl = m * 9.81 * l;
  auto world = [&](double damping_scale, double friction_scale, bool limits, double theta0) {
    std::ostringstream s;
    s << "ground: {enabled: false}\nrobot: {urdf: pendulum_dynamics.urdf, floating_base: false, "
      << "joint_damping_scale: " << damping_scale << ", joint_friction_scale: " << friction_scale
      << ", joint_limits: " << (limits ? "true" : "false") << ", initial_joints: {hinge: " << theta0 << "}}\n";
    return ParseWorldConfig(s.str(), "dyn-world", kData);
  };
  {  // damping only: small-angle envelope decays as exp(-d t / (2 I)); compare positive peaks over 6 s
    World w(world(1.0, 0.0, false, 0.1));
    const double d = 0.2;
    double prev = 0.0, prev2 = 0.0, first_peak = 0.0, first_t = 0.0, last_peak = 0.0, last_t = 0.0;
    for (int i = 0; i < 6000; ++i) {
      w.Step();
      const double th = w.EncoderQ()[0];
      if (i >= 2 && prev > prev2 && prev >= th && prev > 0.0) {  // a positive peak at the previous step
        if (first_peak == 0.0) first_peak = prev, first_t = w.Time() - 0.001;
        last_peak = prev, last_t = w.Time() - 0.001;
      }
      prev2 = prev;
      prev = th;
    }
    ASSERT_GT(last_t - first_t, 2.5);
    const double rate = std::log(first_peak / last_peak) / (last_t - first_t);
    EXPECT_NEAR(rate, d / (2.0 * I), 0.03 * d / (2.0 * I)) << "decay rate";
  }
  {  // friction only: the pendulum stops where gravity no longer beats friction, and stays there
    World w(world(0.0, 1.0, false, 0.45));
    for (int i = 0; i < 8000; ++i) w.Step();
    const double th = w.Robot().MultiBody().getJointPos(0);
    EXPECT_LE(mgl * std::abs(std::sin(th)), 0.3 + 1e-6) << th;
    EXPECT_LT(std::abs(w.EncoderQd()[0]), 1e-6);
    EXPECT_LT(std::abs(th), 0.45 - 0.05);  // it did swing and lose energy
    for (int i = 0; i < 1000; ++i) w.Step();
    EXPECT_NEAR(w.Robot().MultiBody().getJointPos(0), th, 1e-6);  // stuck
  }
  {  // limit only: released at 0 with a 3 rad/s kick, the rod never passes 0.5 rad (beyond solver slack)
    World w(world(0.0, 0.0, true, 0.0));
    w.Robot().MultiBody().setJointVel(0, 3.0);
    double max_th = 0.0;
    for (int i = 0; i < 2000; ++i) {
      w.Step();
      max_th = std::max(max_th, w.EncoderQ()[0]);
    }
    EXPECT_GT(max_th, 0.45);  // 3 rad/s would reach ~0.9 rad without the limit
    EXPECT_LT(max_th, 0.52);
  }
}

std::string DoorWorld(double k, double d, double coulomb, double mass = 12.0) {
  std::ostringstream s;
  s << "world: {dt: 0.001}\nground: {friction: 0.8}\n"
       "robot: {urdf: pendulum.urdf, floating_base: false, collisions: false, base_position: [5, 5, 0]}\n"
       "objects:\n"
       "  - {kind: door, name: door, position: [1, 0, 0], yaw: 0.3, width: 0.9, height: 2.0, thickness: 0.04, "
       "mass: "
    << mass << ", stiffness: " << k << ", damping: " << d << ", coulomb: " << coulomb
    << ", range: [-2.0, 2.0]}\n";
  return s.str();
}

// A follower force of magnitude F pushing the panel along its normal at distance a from the hinge: torque a F.
void PushDoor(World& w, const DoorSpec& s, double a, double F) {
  const double th = w.Object(0).q[0];
  const Eigen::Matrix3d R = s.hinge_pose.linear() * Eigen::AngleAxisd(th, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d p = s.hinge_pose.translation() + R * Eigen::Vector3d(a, 0.0, 1.0);
  w.ApplyObjectForce(0, F * (R * Eigen::Vector3d::UnitY()), p);
}

TEST(World, DoorStepResponseMatchesMassSpringDamper) {
  const double k = 20.0, d = 4.0;
  World w(ParseWorldConfig(DoorWorld(k, d, 0.0), "door-world", kData));
  ASSERT_EQ(w.NumObjects(), 1);
  const DoorSpec& s = w.Config().doors[0];
  const double I = s.HingeInertia();
  EXPECT_NEAR(I, 12.0 * (0.81 / 3.0 + 0.0016 / 12.0), 1e-12);
  const double a = 0.8, F = 10.0, tau = a * F;
  const double wn = std::sqrt(k / I), zeta = d / (2.0 * std::sqrt(k * I)), wd = wn * std::sqrt(1 - zeta * zeta);
  ASSERT_LT(zeta, 1.0);
  const double th_ss = tau / k;
  double max_err = 0.0;
  for (int i = 0; i < 4000; ++i) {
    PushDoor(w, s, a, F);
    w.Step();
    const double t = w.Time();
    const double ref = th_ss * (1.0 - std::exp(-zeta * wn * t) *
                                          (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t)));
    max_err = std::max(max_err, std::abs(w.Object(0).q[0] - ref));
  }
  EXPECT_LT(max_err, 0.01 * th_ss) << "max error " << max_err << " rad of " << th_ss;
}

// The planner's door model (docs/sim.md): I theta_dd = -k (theta - theta0) - d theta_d - c sign(theta_d) + tau,
// with sticking when |theta_d| is ~0 and the other torques do not overcome c. RK4 at 1 kHz.
double DoorAccel(double th, double thd, double tau, double I, double k, double d, double c) {
  const double drive = -k * th - d * thd + tau;
  if (std::abs(thd) < 1e-9) {
    if (std::abs(drive) <= c) return 0.0;
    return (drive - c * (drive > 0 ? 1.0 : -1.0)) / I;
  }
  return (drive - c * (thd > 0 ? 1.0 : -1.0)) / I;
}

TEST(World, DoorPushedByScriptedForceMatchesPlannerModel) {
  const double k = 5.0, d = 2.0, c = 1.5;  // thesis ch. 3: door stiffness 5
  World w(ParseWorldConfig(DoorWorld(k, d, c), "door-world", kData));
  const DoorSpec& s = w.Config().doors[0];
  const double I = s.HingeInertia(), a = 0.75;
  // Scripted end-effector force: ramps to 12 N over 0.4 s, holds, then drops to 4 N after 1.2 s.
  auto F = [](double t) { return t < 0.4 ? 30.0 * t : (t < 1.2 ? 12.0 : 4.0); };
  double th = 0.0, thd = 0.0, max_err = 0.0, max_th = 0.0;
  const double h = w.Config().dt;
  for (int i = 0; i < 2000; ++i) {
    const double t = i * h;
    PushDoor(w, s, a, F(t));
    w.Step();
    // RK4 of the reference with the force held over the step (zero-order hold, as the sim applies it).
    const double tau = a * F(t);
    auto f = [&](double x, double xd) { return DoorAccel(x, xd, tau, I, k, d, c); };
    const double k1x = thd, k1v = f(th, thd);
    const double k2x = thd + 0.5 * h * k1v, k2v = f(th + 0.5 * h * k1x, thd + 0.5 * h * k1v);
    const double k3x = thd + 0.5 * h * k2v, k3v = f(th + 0.5 * h * k2x, thd + 0.5 * h * k2v);
    const double k4x = thd + h * k3v, k4v = f(th + h * k3x, thd + h * k3v);
    th += h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    thd += h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    max_err = std::max(max_err, std::abs(w.Object(0).q[0] - th));
    max_th = std::max(max_th, std::abs(th));
  }
  ASSERT_GT(max_th, 0.3);  // the door really moved
  EXPECT_LT(max_err, 0.05 * max_th) << "max |theta_sim - theta_model| = " << max_err << " of " << max_th;
}

std::string StandWorld(std::uint64_t seed, double noise) {
  std::ostringstream s;
  s << "world: {dt: 0.001, seed: " << seed << "}\nground: {friction: 0.8}\n"
    << "robot:\n  urdf: " << kAlmaUrdf << "\n  place_on_ground: true\n  base_position: [0, 0, 0.6]\n"
    << "  initial_joints: {LF_HFE: 0.6, LF_KFE: -1.2, RF_HFE: 0.6, RF_KFE: -1.2, LH_HFE: -0.6, LH_KFE: 1.2, "
       "RH_HFE: -0.6, RH_KFE: 1.2, ARM_SH_FLE: 0.0, ARM_EL_FLE: 0.0}\n"
    << "sensors:\n  encoders: {q: {stddev: " << noise << "}, qd: {stddev: " << 10 * noise << "}}\n"
    << "  imu: {angular_velocity: {stddev: " << noise << "}}\n";
  return s.str();
}

// Joint PD gains for standing: stiff legs, softer arm (the light wrist joints limit Kd at 1 kHz).
void StandGains(const World& w, Eigen::VectorXd& kp, Eigen::VectorXd& kd) {
  kp.resize(w.nj());
  kd.resize(w.nj());
  for (int j = 0; j < w.nj(); ++j) {
    const std::string& n = w.JointNames()[j];
    if (n.rfind("ARM_", 0) != 0) {
      kp[j] = 400.0, kd[j] = 10.0;
    } else if (n == "ARM_SH_FLE" || n == "ARM_EL_FLE") {
      kp[j] = 300.0, kd[j] = 5.0;
    } else {
      kp[j] = 10.0, kd[j] = 0.05;
    }
  }
}

TEST(World, AlmaCStandsUnderJointPdFor10s) {
  if (!std::filesystem::exists(kAlmaUrdf)) GTEST_SKIP() << kAlmaUrdf << " missing";
  World w(ParseWorldConfig(StandWorld(1, 0.0), "stand-world", kSrc));
  const int n = w.nj();
  ASSERT_EQ(n, 18);
  Eigen::VectorXd q0 = w.EncoderQ(), tau(n), kp, kd;
  StandGains(w, kp, kd);
  std::vector<int> feet;
  for (const char* f : {"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"}) feet.push_back(w.AddContactFrame(f, 0.06));
  const int ee = w.AddContactFrame("ARM_EE", 0.06);
  Eigen::VectorXd q(w.Robot().nq()), v(w.Robot().nv());
  w.RobotState(q, v);
  const Eigen::Vector3d base0 = q.head<3>();
  for (int i = 0; i < 10000; ++i) {
    tau = kp.cwiseProduct(q0 - w.EncoderQ()) - kd.cwiseProduct(w.EncoderQd());
    w.SetJointTorques(tau);
    w.Step();
  }
  w.RobotState(q, v);
  EXPECT_TRUE(q.allFinite());
  EXPECT_LT((q.head<2>() - base0.head<2>()).norm(), 0.03) << q.head<3>().transpose();
  EXPECT_GT(q[2], 0.3);           // standing, not collapsed
  EXPECT_LT(std::abs(q[2] - base0.z()), 0.08);  // sagging a little under PD is fine
  EXPECT_LT(v.norm(), 0.05) << v.transpose();  // at rest
  EXPECT_LT((w.EncoderQ() - q0).cwiseAbs().maxCoeff(), 0.15);
  // Base stays level.
  const Eigen::Quaterniond quat(q[6], q[3], q[4], q[5]);
  EXPECT_GT((quat.toRotationMatrix() * Eigen::Vector3d::UnitZ()).z(), 0.99);
  // Ground truth contacts: four feet carry the weight, the arm touches nothing.
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  for (int f : feet) {
    EXPECT_TRUE(w.FrameInContact(f));
    total += w.FrameContactForce(f);
  }
  EXPECT_FALSE(w.FrameInContact(ee));
  EXPECT_NEAR(total.z(), w.Robot().TotalMass() * 9.81, 0.05 * w.Robot().TotalMass() * 9.81) << total.transpose();
  EXPECT_LT(total.head<2>().norm(), 5.0);
  // IMU at rest: proper acceleration ~ +g up in the base frame.
  EXPECT_NEAR(w.Imu().linear_acceleration.norm(), 9.81, 0.2);
}

TEST(World, StepDoesNotAllocate) {
  if (!std::filesystem::exists(kAlmaUrdf)) GTEST_SKIP() << kAlmaUrdf << " missing";
  WorldConfig c = ParseWorldConfig(StandWorld(1, 1e-3), "stand-world", kSrc);
  DoorSpec door;
  door.name = "door";
  door.hinge_pose.translation() = Eigen::Vector3d(0.5, 0.45, 0.0);
  door.hinge_pose.linear() = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  door.rest_angle = -0.6;
  door.lower = -0.8;
  door.stiffness = 20.0;
  door.coulomb = 0.5;
  c.doors.push_back(door);  // the door's spring presses the panel onto the front legs: robot-door contact
  World w(c);
  w.AddContactFrame("LF_FOOT", 0.06);
  Eigen::VectorXd q0 = w.EncoderQ(), kp, kd, tau(w.nj());
  StandGains(w, kp, kd);
  auto step = [&] {
    tau.noalias() = kp.cwiseProduct(q0 - w.EncoderQ());
    tau.noalias() -= kd.cwiseProduct(w.EncoderQd());
    w.SetJointTorques(tau);
    w.ApplyObjectForce(0, Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(0.5, 0.0, 1.0));
    w.Step();
  };
  for (int i = 0; i < 3000; ++i) step();  // warm-up: Bullet's pools and arrays reach their sizes
  EXPECT_GT(w.ContactPoints(0), 0);
  g_allocs = 0;
  g_bt_allocs = 0;
  g_count_allocs = true;
  for (int i = 0; i < 1000; ++i) step();
  g_count_allocs = false;
  EXPECT_TRUE(g_bt_alloc_installed);
  EXPECT_EQ(g_allocs.load(), 0) << "operator new calls in 1000 steps";
  // Bullet itself allocates when a broadphase pair (re)appears (btCompoundCollisionAlgorithm creates its child
  // algorithms): a handful per thousand steps with a leg grazing the door, never one per step.
  EXPECT_LE(g_bt_allocs.load(), 20) << "Bullet allocations in 1000 steps";
}

TEST(World, SameSeedSameTrajectory) {
  if (!std::filesystem::exists(kAlmaUrdf)) GTEST_SKIP() << kAlmaUrdf << " missing";
  auto run = [](std::uint64_t seed) {
    World w(ParseWorldConfig(StandWorld(seed, 1e-3), "stand-world", kSrc));
    Eigen::VectorXd q0 = w.EncoderQ(), kp, kd;
    StandGains(w, kp, kd);
    std::vector<double> traj;
    for (int i = 0; i < 500; ++i) {
      w.SetJointTorques(kp.cwiseProduct(q0 - w.EncoderQ()) - kd.cwiseProduct(w.EncoderQd()));
      w.Step();
      traj.insert(traj.end(), w.EncoderQ().data(), w.EncoderQ().data() + w.nj());
    }
    return traj;
  };
  const auto a = run(7), b = run(7), c = run(8);
  EXPECT_EQ(a, b);  // bitwise identical, full trajectory
  EXPECT_NE(a, c);  // noise really depends on the seed
}

void ExpectError(const std::string& yaml, const std::vector<std::string>& fragments) {
  try {
    ParseWorldConfig(yaml, "bad.yaml", kData);
    FAIL() << "no error for:\n" << yaml;
  } catch (const std::runtime_error& e) {
    for (const auto& f : fragments) EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what();
  }
}

TEST(World, BadWorldFilesAreClearErrors) {
  const std::string robot = "robot: {urdf: pendulum.urdf, floating_base: false}\n";
  ExpectError(robot + "objects:\n  - {kind: ball, radius: 0.1, mass: -1}\n",
              {"bad.yaml", "objects[0].mass", "positive"});
  ExpectError(robot + "objects:\n  - {kind: door, mass: 5}\n  - {kind: teapot}\n",
              {"bad.yaml", "objects[1].kind", "teapot", "door, ball or box"});
  ExpectError("robot: {urdf: missing_robot.urdf}\n", {"bad.yaml", "robot.urdf", "missing_robot.urdf"});
  ExpectError("world: {dt: 0.001}\n", {"bad.yaml", "robot"});
  ExpectError(robot + "objects:\n  - {kind: box, size: [1, 1], mass: 1}\n", {"objects[0].size", "3 numbers"});
  ExpectError(robot + "objects:\n  - {kind: door, widht: 1}\n", {"objects[0].widht", "unknown key"});
  ExpectError(robot + "ground: {friction: -0.5}\n", {"ground.friction", ">= 0"});
  ExpectError(robot + "objects:\n  - {kind: door, range: [1, -1]}\n", {"objects[0].range"});
  ExpectError(robot + "sensors: {imu: {angular_velocity: {stddev: -1}}}\n", {"sensors.imu.angular_velocity.stddev"});
  // Errors that need the URDF: unknown initial joint.
  EXPECT_THROW(World(ParseWorldConfig("robot: {urdf: pendulum.urdf, floating_base: false, initial_joints: {nope: 1}}",
                                      "bad.yaml", kData)),
               std::runtime_error);
  // A file that does not exist.
  EXPECT_THROW(LoadWorldConfig("/nonexistent/world.yaml"), std::runtime_error);
}

TEST(World, ConfigWorldFilesLoad) {
  for (const auto& entry : std::filesystem::directory_iterator(kSrc + "/config/worlds")) {
    if (entry.path().extension() != ".yaml" || entry.path().string().find(".launch.") != std::string::npos) continue;
    SCOPED_TRACE(entry.path().string());
    WorldConfig c = LoadWorldConfig(entry.path().string());
    World w(c);
    for (int i = 0; i < 10; ++i) w.Step();
    Eigen::VectorXd q(w.Robot().nq()), v(w.Robot().nv());
    w.RobotState(q, v);
    EXPECT_TRUE(q.allFinite());
  }
}

TEST(World, BallFallsAndBounces) {
  World w(ParseWorldConfig("robot: {urdf: pendulum.urdf, floating_base: false, collisions: false}\n"
                           "ground: {restitution: 1.0}\n"
                           "objects:\n  - {kind: ball, name: b, radius: 0.1, mass: 0.4, restitution: 0.8, "
                           "position: [0, 3, 1.1]}\n  - {kind: box, name: crate, size: [0.4, 0.4, 0.4], mass: 3, "
                           "position: [0, 5, 0.2]}\n",
                           "ball-world", kData));
  ASSERT_EQ(w.NumObjects(), 2);
  // Free fall for 0.3 s: z = 1.1 - g t^2 / 2 (semi-implicit Euler: within 1 mm).
  for (int i = 0; i < 300; ++i) w.Step();
  EXPECT_NEAR(w.Object(0).q[2], 1.1 - 0.5 * 9.81 * 0.09, 2e-3);
  EXPECT_STREQ(w.Object(0).name, "b");
  double max_up = 0.0;
  for (int i = 0; i < 1500; ++i) {
    w.Step();
    max_up = std::max(max_up, w.Object(0).v[2]);
    EXPECT_GT(w.Object(0).q[2], 0.08);  // never through the ground
  }
  EXPECT_GT(max_up, 1.0);  // bounced
  EXPECT_NEAR(w.Object(1).q[2], 0.2, 0.01);  // the box rests on the ground
}


// ---- Grasp (docs/sim.md, "Grasp"): a ball held at a robot frame until released. ----

std::string GripperWorld(double theta0, const std::string& ball) {
  return "world: {dt: 0.001, seed: 3}\nground: {enabled: false}\n"
         "robot: {urdf: pendulum_gripper.urdf, floating_base: false, initial_joints: {hinge: " +
         std::to_string(theta0) + "}}\nobjects:\n  - " + ball + "\n";
}

// The held ball loads the link: the pendulum with a 0.3 kg ball at its 1 m tip has the period of the compound
// pendulum plus a point mass there (the point-to-point constraint carries force, not torque: the ball's own
// rotational inertia does not count), and the ball stays at the tip, without contacts with the gripper it sits in.
TEST(World, HeldBallFollowsTheLinkAndLoadsIt) {
  const double theta0 = 0.3, mb = 0.3;
  World w(ParseWorldConfig(GripperWorld(theta0, "{kind: ball, name: ball, radius: 0.05, mass: 0.3, attached_to: gripper}"),
                           "grasp-world", kData));
  ASSERT_EQ(w.NumObjects(), 1);
  EXPECT_TRUE(w.Held(0));
  EXPECT_STREQ(w.GraspFrame(0), "gripper");
  const double I = 0.04 + 1.2 * 0.25 + mb * 1.0, mgl = (1.2 * 0.5 + mb * 1.0) * 9.81;
  const double T_ref = 4.0 * std::sqrt(I / mgl) * EllipticK(std::sin(theta0 / 2.0));
  std::vector<double> crossings;
  double prev = w.EncoderQ()[0], worst = 0.0;
  int contacts = 0;
  for (int k = 0; k < 8000; ++k) {
    w.Step();
    const double th = w.EncoderQ()[0];
    if (prev > 0.0 && th <= 0.0) crossings.push_back(w.Time() - w.Config().dt * th / (th - prev));
    prev = th;
    const Eigen::Vector3d tip = w.Robot().FramePose("gripper").translation();
    const ObjectTruth b = w.Object(0);
    worst = std::max(worst, (Eigen::Vector3d(b.q[0], b.q[1], b.q[2]) - tip).norm());
    contacts += w.ContactPoints(0);
  }
  EXPECT_LT(worst, 1e-3) << "the held ball drifted from the frame by " << worst << " m";
  EXPECT_EQ(contacts, 0) << "a held ball must not collide with the robot";
  ASSERT_GE(crossings.size(), 4u);
  const double T = (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
  EXPECT_NEAR(T, T_ref, 2e-3 * T_ref) << "T = " << T << " analytic (rod + point mass) " << T_ref;
  const double T_free = 4.0 * std::sqrt(0.34 / (0.6 * 9.81)) * EllipticK(std::sin(theta0 / 2.0));
  EXPECT_GT(std::abs(T - T_free), 0.02) << "the ball did not load the pendulum";
}

// Released at the bottom of the swing, the ball leaves with the tip's velocity and flies ballistic
// (x = x0 + v0 t, z = z0 + vz0 t - g t^2 / 2), while the pendulum swings on; Release and the steps right after it
// do not allocate; a second release is reported as already done.
TEST(World, ReleasedBallFliesBallistic) {
  World w(ParseWorldConfig(GripperWorld(0.8, "{kind: ball, name: ball, radius: 0.05, mass: 0.3, attached_to: gripper}"),
                           "grasp-world", kData));
  double prev = w.EncoderQ()[0];
  for (int k = 0; k < 5000; ++k) {  // to the first downward zero crossing: the tip moves fastest, horizontally
    w.Step();
    if (prev > 0.0 && w.EncoderQ()[0] <= 0.0) break;
    prev = w.EncoderQ()[0];
  }
  ASSERT_TRUE(w.Held(0));
  const ObjectTruth b0 = w.Object(0);
  const Eigen::Vector3d p0(b0.q[0], b0.q[1], b0.q[2]), v0(b0.v[0], b0.v[1], b0.v[2]);
  EXPECT_GT(v0.norm(), 1.0);  // it moves with the tip (about 2.5 m/s)
  g_allocs.store(0);
  g_bt_allocs.store(0);
  g_count_allocs.store(true);
  const GraspStatus first = w.Release(0);
  const double t0 = w.Time();
  double worst = 0.0;
  for (int k = 0; k < 400; ++k) {
    w.Step();
    const double t = w.Time() - t0;
    const ObjectTruth b = w.Object(0);
    const Eigen::Vector3d expected = p0 + v0 * t + Eigen::Vector3d(0, 0, -0.5 * 9.81 * t * t);
    worst = std::max(worst, (Eigen::Vector3d(b.q[0], b.q[1], b.q[2]) - expected).norm());
    // Count Release and the steps while the ball is still inside the gripper's bounding box: once it is clear,
    // its collisions with the robot are back and Bullet allocates the new broadphase pair (docs/sim.md, "Notes").
    if (k == 50) g_count_allocs.store(false);
  }
  EXPECT_EQ(first, GraspStatus::kReleased);
  EXPECT_FALSE(w.Held(0));
  EXPECT_STREQ(w.GraspFrame(0), "");
  // Semi-implicit Euler at 1 kHz: within 2 mm over 0.4 s.
  EXPECT_LT(worst, 2e-3) << "the released ball left the ballistic path by " << worst << " m";
  EXPECT_EQ(g_allocs.load(), 0) << "operator new during Release / Step";
  EXPECT_EQ(g_bt_allocs.load(), 0) << "btAlignedAlloc during Release / Step";
  EXPECT_EQ(w.Release(0), GraspStatus::kAlreadyReleased);
  // The pendulum swings on (its own period again, without the ball): it is not stuck to the ball.
  EXPECT_NE(w.EncoderQ()[0], 0.0);
}

// Releasing what is not held: an unknown object (index or name) or a free ball is a status, never a crash; a bad
// attached_to is an error of the world file naming the key.
TEST(World, ReleaseOfAnUnknownObjectIsRejected) {
  World w(ParseWorldConfig(GripperWorld(0.0, "{kind: ball, name: free_ball, radius: 0.05, mass: 0.3, position: [1, 0, 1]}"),
                           "grasp-world", kData));
  EXPECT_EQ(w.Release(-1), GraspStatus::kUnknownObject);
  EXPECT_EQ(w.Release(7), GraspStatus::kUnknownObject);
  EXPECT_EQ(w.ObjectIndex("no_such_ball"), -1);
  EXPECT_EQ(w.Release(w.ObjectIndex("no_such_ball")), GraspStatus::kUnknownObject);
  EXPECT_EQ(w.Release(w.ObjectIndex("free_ball")), GraspStatus::kNotGrasped);
  EXPECT_STREQ(ToString(GraspStatus::kUnknownObject), "no such object");
  EXPECT_NE(std::string(ToString(GraspStatus::kNotGrasped)).find("attached_to"), std::string::npos);
  w.Step();
  EXPECT_TRUE(std::isfinite(w.Object(0).q[2]));
  try {
    World bad(ParseWorldConfig(GripperWorld(0.0, "{kind: ball, radius: 0.05, mass: 0.3, attached_to: no_link}"),
                               "grasp.yaml", kData));
    FAIL() << "no error for an unknown attached_to link";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("grasp.yaml: key 'objects[0].attached_to'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no_link"), std::string::npos) << e.what();
  }
  ExpectError(GripperWorld(0.0, "{kind: ball, radius: 0.05, attached_to: gripper, position: [0, 0, 1]}"),
              {"bad.yaml", "objects[0].position", "attached_to"});
}

}  // namespace
}  // namespace alma::sim
