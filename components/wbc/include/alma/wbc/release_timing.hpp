#pragma once
// Release timing of a held ball at the control rate (thesis 3.4.2: with the relaxed complementarity the planner
// chooses when the ball leaves the hand; docs/wbc.md, "Release timing").
//
// The planner decides the release at its own rate (60 Hz). Its release node k_r is the first node from which no
// manipulation pair pushes the object any more (|f_m,l(i,j)| <= force_threshold at every later node, (2.16)); the
// planned release time is t_r = t0 + k_r dt. One node of a fast throw is worth about 0.2 m of range, and the WBC's
// first-order hold of the planned joint velocities already slows the hand during node k_r - 1. This executor picks
// the instant within [t_r - window_s, t_r] from the measured hand (the held ball moves with its frame):
//   planned landing   L* = B(p_o,kr, v_o,kr)            (the plan's ball state at the release node)
//   measured landing  L(t) = B(r_IF(q), v_F(q, v))        (ForwardKinematics of the measured robot)
//   B(p, v) = p_xy + v_xy T,  T > 0 with p_z + v_z T - g T^2 / 2 = landing_height   (ballistic flight)
// and lets go once e(t) = |L(t) - L*| has risen tolerance_m above the smallest e(t) seen in the window (the throw
// has passed its best instant), or at t_r at the latest. A plan without any force on the object releases at once
// (the planner's own rule). DDS-free; allocation-free and throw-free after construction.
#include "alma/model/data.hpp"
#include "alma/model/model.hpp"
#include "alma/wbc/plan_adapter.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <string>

namespace alma::wbc {

struct ReleaseTimingConfig {
  int object = 0;                  ///< planner object index (a ball: 3 position dofs)
  std::string frame = "ARM_EE";    ///< robot frame that holds it
  double force_threshold = 1.0;    ///< [N] planned force at or below this: the pair does not push the object
  double window_s = 0.05;          ///< [s] the release may come this much before the planned release time
  double tolerance_m = 0.005;      ///< [m] rise of the landing error above its minimum that ends the window
  double landing_height = 0.05;    ///< [m] height of the ball's centre when it lands (its radius on flat ground)
};

/// What the last Update saw (for logs and tests).
struct ReleaseObservation {
  bool planned = false;            ///< the plan releases the object within its horizon
  double planned_time_s = 0.0;     ///< t_r relative to the plan's t0
  double landing_error_m = -1.0;   ///< e(t) (-1: outside the window or no landing)
};

class ReleaseTiming {
 public:
  /// Throws std::invalid_argument naming the field when the object is not a 3-dof planner object of `layout`, the
  /// frame is unknown or a setting is out of range.
  ReleaseTiming(const model::Model& model, const PlanAdapterConfig& layout, const ReleaseTimingConfig& config);

  /// One control cycle: the newest validated plan, the cycle's time and the measured robot (nq, nv). Returns true
  /// on the cycle the object is to be let go, and from then on (latched until Reset()).
  bool Update(const PlanView& plan, uint64_t now_ns, const Eigen::VectorXd& q, const Eigen::VectorXd& v);
  bool released() const { return released_; }
  const ReleaseObservation& observation() const { return observation_; }
  const ReleaseTimingConfig& config() const { return config_; }
  void Reset();

  /// B(p, v): where a ball at p with velocity v reaches `height` on its way down; false if it never does.
  static bool LandingPoint(const Eigen::Vector3d& p, const Eigen::Vector3d& v, double height, double gravity,
                           Eigen::Vector2d& landing);

 private:
  /// First node from which no pair pushes the object (nodes: none within the horizon).
  int ReleaseNode(const PlanView& plan) const;

  const model::Model& model_;
  ReleaseTimingConfig config_;
  model::Data<double> data_;
  int frame_ = -1;
  int nx_ = 0, nu_ = 0, num_points_ = 0, object_position_ = 0, object_velocity_ = 0;
  int first_force_ = 0;  ///< u index of f_m of pair l(0, object); point i adds 3 i
  double gravity_ = 9.81;
  bool released_ = false, in_window_ = false;
  double min_error_ = 0.0;
  ReleaseObservation observation_;
};

}  // namespace alma::wbc
