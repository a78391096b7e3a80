// ReleaseTiming on hand-built plans (ALMA C, contact points ARM_EE and ARM_ELBOW, one ball: nx 30, nu 42): the
// release comes at the best instant of a measured throw within the window before the plan's release, never before
// the window, at the planned release at the latest, at once when the plan has let go, never when the plan pushes to
// the end of its horizon; bad configurations name the field; Update allocates nothing.
#include "alma/model/algorithms.hpp"
#include "alma/planner/layout.hpp"
#include "alma/testing/allocation_counter.hpp"
#include "alma/wbc/release_timing.hpp"
#include "alma/wbc/wbc_component.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace alma::wbc {
namespace {

using planner::Layout;

const model::Model& AlmaC() {
  static const model::Model m =
      model::Model::FromUrdfFile(std::string(ALMA_SOURCE_DIR) + "/config/robot/alma_c.urdf", model::ModelOptions::AlmaC());
  return m;
}

PlanAdapterConfig BallLayout() {
  PlanAdapterConfig c;
  c.manipulation_frames = {"ARM_EE", "ARM_ELBOW"};
  c.object_dofs = {3};
  return c;
}

constexpr uint64_t kT0 = 2'000'000'000ull;
constexpr double kDt = 0.02;
constexpr int kNodes = 20;
constexpr int kReleaseNode = 5;  // pushed over nodes 0..4, free from node 5 (t_r = 0.1 s after t0)

/// The measured robot: standing, the arm swinging with joint speed s along a fixed direction.
struct Throw {
  Eigen::VectorXd q, v;
  explicit Throw(const model::Model& m) : q(m.Neutral()), v(Eigen::VectorXd::Zero(m.nv())) {
    q(2) = 0.55;
    const int arm = 7 + 12;  // ARM_SH_ROT in q
    q(arm + 1) = 0.6;        // shoulder flexion
    q(arm + 2) = -1.0;       // elbow flexion
  }
  void Speed(double s) {
    v.setZero();
    v(6 + 12 + 1) = -s;        // shoulder flexes up and forward
    v(6 + 12 + 2) = 0.5 * s;
  }
  /// Frame position and velocity of ARM_EE at speed s.
  void Hand(const model::Model& m, double s, Eigen::Vector3d& p, Eigen::Vector3d& pd) {
    Speed(s);
    model::Data<double> d(m);
    model::ForwardKinematics(m, d, q, v);
    const int f = m.FrameIndex("ARM_EE");
    p = d.frame_position[f];
    pd = model::FrameVelocity(m, d, f).head<3>();
  }
};

/// A plan that pushes the ball with `force` N (through ARM_ELBOW, pair l(1, 0)) until `release_node` and then lets
/// it go with the hand's state at speed s_star.
msg::MpcPlan MakePlan(const Eigen::Vector3d& p_r, const Eigen::Vector3d& v_r, int release_node, double force) {
  const Layout l(18, 4, 2, {3});
  msg::MpcPlan p{};
  p.t0_ns(kT0);
  p.dt(kDt);
  p.nodes(kNodes);
  p.nx(l.nx());
  p.nu(l.nu());
  p.x().assign(static_cast<size_t>(kNodes) * l.nx(), 0.0);
  p.u().assign(static_cast<size_t>(kNodes) * l.nu(), 0.0);
  p.foot_contact().assign(kNodes, 0x0f);
  p.manip_contact().assign(kNodes, 0);
  for (int k = 0; k < kNodes; ++k) {
    double* x = p.x().data() + static_cast<size_t>(k) * l.nx();
    for (int i = 0; i < 3; ++i) {
      x[l.ObjectPosition(0) + i] = p_r(i);
      x[l.ObjectVelocity(0) + i] = v_r(i);
    }
    if (k < release_node) p.u()[static_cast<size_t>(k) * l.nu() + l.ManipulationForce(l.Pair(1, 0)) + 0] = force;
  }
  return p;
}

uint64_t At(double t) { return kT0 + static_cast<uint64_t>(std::llround(t * 1e9)); }

TEST(ReleaseTiming, LandingPointIsBallistic) {
  Eigen::Vector2d l;
  ASSERT_TRUE(ReleaseTiming::LandingPoint({0.0, 0.0, 1.0}, {2.0, -1.0, 0.0}, 0.0, 9.81, l));
  const double T = std::sqrt(2.0 / 9.81);
  EXPECT_NEAR(l.x(), 2.0 * T, 1e-12);
  EXPECT_NEAR(l.y(), -T, 1e-12);
  ASSERT_TRUE(ReleaseTiming::LandingPoint({0.0, 0.0, 0.5}, {1.0, 0.0, 3.0}, 0.5, 9.81, l));  // up and back down
  EXPECT_NEAR(l.x(), 2.0 * 3.0 / 9.81, 1e-12);
  EXPECT_FALSE(ReleaseTiming::LandingPoint({0.0, 0.0, 0.1}, {1.0, 0.0, 0.5}, 1.0, 9.81, l));  // never that high
}

TEST(ReleaseTiming, LetsGoAtTheBestInstantOfTheMeasuredThrow) {
  const model::Model& m = AlmaC();
  Throw th(m);
  const double s_star = 2.0;  // the plan lets go of the ball at this arm speed
  Eigen::Vector3d p_r, v_r;
  th.Hand(m, s_star, p_r, v_r);
  const msg::MpcPlan plan = MakePlan(p_r, v_r, kReleaseNode, 5.0);
  ReleaseTimingConfig c;
  c.object = 0;
  c.frame = "ARM_EE";
  c.window_s = 0.05;
  c.tolerance_m = 0.005;
  c.landing_height = 0.05;
  ReleaseTiming r(m, BallLayout(), c);
  // The arm accelerates: s = 40 t (1 kHz), s_star at t = 0.05 s, inside the window [0.05, 0.1].
  double released_at = -1.0;
  for (int i = 0; i <= 100; ++i) {
    const double t = i * 1e-3;
    th.Speed(40.0 * t);
    if (r.Update(ViewOf(plan), At(t), th.q, th.v)) {
      released_at = t;
      break;
    }
    EXPECT_FALSE(r.released());
  }
  ASSERT_GT(released_at, 0.0) << "no release";
  EXPECT_TRUE(r.observation().planned);
  EXPECT_NEAR(r.observation().planned_time_s, kReleaseNode * kDt, 1e-12);
  // Just past the best instant (s_star at 0.05 s): within the few cycles the error needs to rise by 5 mm.
  EXPECT_GE(released_at, 0.05);
  EXPECT_LT(released_at, 0.06);
  EXPECT_GT(r.observation().landing_error_m, 0.0);
  EXPECT_LT(r.observation().landing_error_m, 0.05);
  EXPECT_TRUE(r.Update(ViewOf(plan), At(released_at + 0.001), th.q, th.v)) << "latched";
  r.Reset();
  EXPECT_FALSE(r.released());
}

TEST(ReleaseTiming, NeverBeforeTheWindowAndAtThePlannedReleaseAtTheLatest) {
  const model::Model& m = AlmaC();
  Throw th(m);
  Eigen::Vector3d p_r, v_r;
  th.Hand(m, 2.0, p_r, v_r);
  const msg::MpcPlan plan = MakePlan(p_r, v_r, kReleaseNode, 5.0);
  ReleaseTimingConfig c;
  c.window_s = 0.03;
  ReleaseTiming r(m, BallLayout(), c);
  // The hand is on the plan's throw (s = 2) from the start, but the window opens only at t_r - 0.03 = 0.07 s.
  th.Speed(2.0);
  for (int i = 0; i < 70; ++i) EXPECT_FALSE(r.Update(ViewOf(plan), At(i * 1e-3), th.q, th.v)) << i;
  // A throw still getting better at t_r (the hand slower than the plan's): released at t_r.
  ReleaseTiming late(m, BallLayout(), c);
  double released_at = -1.0;
  for (int i = 0; i <= 120 && released_at < 0.0; ++i) {
    th.Speed(0.5 + 5.0 * i * 1e-3);  // below s_star = 2 until t = 0.3 s
    if (late.Update(ViewOf(plan), At(i * 1e-3), th.q, th.v)) released_at = i * 1e-3;
  }
  EXPECT_NEAR(released_at, kReleaseNode * kDt, 1e-9);
}

TEST(ReleaseTiming, FollowsThePlansDecision) {
  const model::Model& m = AlmaC();
  Throw th(m);
  Eigen::Vector3d p_r, v_r;
  th.Hand(m, 2.0, p_r, v_r);
  th.Speed(2.0);  // the hand exactly on the plan's throw
  ReleaseTimingConfig c;
  // Pushed up to the end of the horizon: no release, however good the throw looks.
  ReleaseTiming held(m, BallLayout(), c);
  const msg::MpcPlan pushing = MakePlan(p_r, v_r, kNodes, 5.0);
  for (int i = 0; i < 300; ++i) EXPECT_FALSE(held.Update(ViewOf(pushing), At(i * 1e-3), th.q, th.v));
  EXPECT_FALSE(held.observation().planned);
  // Forces at or below the threshold are no push: this plan has let go already.
  ReleaseTiming gone(m, BallLayout(), c);
  EXPECT_TRUE(gone.Update(ViewOf(MakePlan(p_r, v_r, kReleaseNode, 0.9)), At(0.0), th.q, th.v));
  // A plan of another layout is not read.
  ReleaseTiming other(m, BallLayout(), c);
  msg::MpcPlan bad = MakePlan(p_r, v_r, 0, 0.0);
  bad.nu(bad.nu() - 1);
  EXPECT_FALSE(other.Update(ViewOf(bad), At(0.0), th.q, th.v));
}

TEST(ReleaseTiming, BadConfigurationNamesTheField) {
  const model::Model& m = AlmaC();
  auto message = [&](ReleaseTimingConfig c, PlanAdapterConfig l) {
    try {
      ReleaseTiming r(m, l, c);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  ReleaseTimingConfig c;
  c.object = 1;
  EXPECT_NE(message(c, BallLayout()).find("object 1 is not a planner object"), std::string::npos);
  c.object = 0;
  PlanAdapterConfig door = BallLayout();
  door.object_dofs = {1};
  EXPECT_NE(message(c, door).find("is not a ball"), std::string::npos);
  c.frame = "ARM_HAND";
  EXPECT_NE(message(c, BallLayout()).find("frame 'ARM_HAND'"), std::string::npos);
  c.frame = "ARM_EE";
  c.window_s = -0.1;
  EXPECT_NE(message(c, BallLayout()).find("window_s"), std::string::npos);
}

TEST(ReleaseTiming, UpdateAllocatesNothing) {
  const model::Model& m = AlmaC();
  Throw th(m);
  Eigen::Vector3d p_r, v_r;
  th.Hand(m, 2.0, p_r, v_r);
  const msg::MpcPlan plan = MakePlan(p_r, v_r, kReleaseNode, 5.0);
  ReleaseTiming r(m, BallLayout(), ReleaseTimingConfig{});
  const PlanView view = ViewOf(plan);
  alma::testing::StartCountingAllocations();
  for (int i = 0; i <= 100; ++i) {
    th.v(6 + 12 + 1) = -40.0 * i * 1e-3;  // no Eigen temporaries: write the joint speed in place
    r.Update(view, At(i * 1e-3), th.q, th.v);
  }
  const size_t allocations = alma::testing::StopCountingAllocations();
  EXPECT_TRUE(r.released());
  EXPECT_EQ(allocations, 0u);
}

}  // namespace
}  // namespace alma::wbc
