#include "alma/wbc/release_timing.hpp"

#include "alma/model/algorithms.hpp"
#include "alma/planner/layout.hpp"

#include <cmath>
#include <stdexcept>

namespace alma::wbc {

ReleaseTiming::ReleaseTiming(const model::Model& model, const PlanAdapterConfig& layout_config,
                             const ReleaseTimingConfig& config)
    : model_(model), config_(config), data_(model) {
  const planner::Layout layout(layout_config.num_joints, static_cast<int>(layout_config.foot_frames.size()),
                               static_cast<int>(layout_config.manipulation_frames.size()), layout_config.object_dofs,
                               layout_config.previous_arm_velocities);
  if (config.object < 0 || config.object >= layout.NumObjects())
    throw std::invalid_argument("release timing: object " + std::to_string(config.object) + " is not a planner object (" +
                                std::to_string(layout.NumObjects()) + " objects)");
  if (layout.ObjectDofs(config.object) != 3)
    throw std::invalid_argument("release timing: object " + std::to_string(config.object) +
                                " is not a ball (3 position dofs), it has " +
                                std::to_string(layout.ObjectDofs(config.object)));
  if (!model.HasFrame(config.frame))
    throw std::invalid_argument("release timing: frame '" + config.frame + "' is not a frame of the model");
  if (!(config.force_threshold >= 0.0) || !(config.window_s >= 0.0) || !(config.tolerance_m >= 0.0) ||
      !std::isfinite(config.landing_height))
    throw std::invalid_argument("release timing: force_threshold, window_s and tolerance_m must be >= 0 and "
                                "landing_height finite");
  frame_ = model.FrameIndex(config.frame);
  nx_ = layout.nx();
  nu_ = layout.nu();
  num_points_ = layout.NumManipulationPoints();
  object_position_ = layout.ObjectPosition(config.object);
  object_velocity_ = layout.ObjectVelocity(config.object);
  first_force_ = layout.ManipulationForce(layout.Pair(0, config.object));
  gravity_ = -model.gravity().z();
}

void ReleaseTiming::Reset() {
  released_ = false;
  in_window_ = false;
  min_error_ = 0.0;
  observation_ = ReleaseObservation{};
}

bool ReleaseTiming::LandingPoint(const Eigen::Vector3d& p, const Eigen::Vector3d& v, double height, double gravity,
                                 Eigen::Vector2d& landing) {
  // p_z + v_z T - g T^2 / 2 = height: the later root T = (v_z + sqrt(v_z^2 + 2 g (p_z - height))) / g.
  const double disc = v.z() * v.z() + 2.0 * gravity * (p.z() - height);
  if (!(gravity > 0.0) || !(disc >= 0.0)) return false;
  const double T = (v.z() + std::sqrt(disc)) / gravity;
  if (!(T >= 0.0)) return false;
  landing = p.head<2>() + v.head<2>() * T;
  return landing.allFinite();
}

int ReleaseTiming::ReleaseNode(const PlanView& plan) const {
  // u of node k is pushed over [t_k, t_k+1): the object is free from the node after the last push.
  int release = 0;
  for (int k = 0; k < plan.nodes; ++k) {
    const double* u = plan.u + static_cast<size_t>(k) * nu_;
    for (int i = 0; i < num_points_; ++i) {
      const Eigen::Map<const Eigen::Vector3d> f(u + first_force_ + 3 * i);
      if (f.norm() > config_.force_threshold) release = k + 1;
    }
  }
  return release;
}

bool ReleaseTiming::Update(const PlanView& plan, uint64_t now_ns, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  if (released_) return true;
  observation_ = ReleaseObservation{};
  if (plan.nodes < 2 || plan.nx != nx_ || plan.nu != nu_ || !(plan.dt > 0.0) ||
      plan.x_size < static_cast<size_t>(plan.nodes) * nx_ || plan.u_size < static_cast<size_t>(plan.nodes) * nu_)
    return false;  // not a plan of this layout (the component validates plans before)
  const int k_r = ReleaseNode(plan);
  if (k_r >= plan.nodes) {  // pushed up to the end of the horizon: no release planned
    in_window_ = false;
    return false;
  }
  observation_.planned = true;
  observation_.planned_time_s = k_r * plan.dt;
  const double t = (static_cast<double>(now_ns) - static_cast<double>(plan.t0_ns)) * 1e-9;  // since t0
  if (k_r == 0 || t >= observation_.planned_time_s) return released_ = true;  // the plan has let go already
  if (t < observation_.planned_time_s - config_.window_s) {  // too early (or the planned release moved later)
    in_window_ = false;
    return false;
  }
  const double* x_r = plan.x + static_cast<size_t>(k_r) * nx_;
  Eigen::Vector2d planned, measured;
  if (!LandingPoint(Eigen::Map<const Eigen::Vector3d>(x_r + object_position_),
                    Eigen::Map<const Eigen::Vector3d>(x_r + object_velocity_), config_.landing_height, gravity_,
                    planned))
    return false;  // the planned ball never comes down to the landing height: wait for t_r
  model::ForwardKinematics(model_, data_, q, v);
  const Eigen::Vector3d p = data_.frame_position[frame_];
  const Eigen::Vector3d pd = model::FrameVelocity(model_, data_, frame_).head<3>();
  if (!LandingPoint(p, pd, config_.landing_height, gravity_, measured)) return false;
  const double e = (measured - planned).norm();
  observation_.landing_error_m = e;
  if (!in_window_ || e < min_error_) min_error_ = e;
  in_window_ = true;
  if (e > min_error_ + config_.tolerance_m) released_ = true;  // past the throw's best instant
  return released_;
}

}  // namespace alma::wbc
