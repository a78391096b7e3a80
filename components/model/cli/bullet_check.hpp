#pragma once
// `alma model check`: our dynamics against Bullet's Featherstone btMultiBody (alma::sim::BulletRobot) on random
// states within the joint limits. Also used by the model tests.
#include <string>
#include <vector>

namespace alma::model {

struct BulletCheckOptions {
  int samples = 300;
  double tolerance = 1e-6;  ///< worst relative error allowed
  unsigned seed = 1;
  bool floating_base = true;
};

/// Worst relative errors over the samples (max-norm of the difference over max-norm of Bullet's value).
struct BulletCheckResult {
  int samples = 0;
  int nq = 0, nv = 0;
  double mass_matrix = 0.0;        ///< M(q)
  double nonlinear_effects = 0.0;  ///< b(q, v)
  double forward_dynamics = 0.0;   ///< vdot = FD(q, v, tau)
  double frame_position = 0.0;     ///< r_IF of every URDF link (over max(|r_IF|, 1 m))
  double frame_rotation = 0.0;     ///< R_IF of every URDF link
  double center_of_mass = 0.0;     ///< r_IG (over max(|r_IG|, 1 m))
  double cmm = 0.0;  ///< A(q) v against the sum of Bullet's link momenta about the CoM
  std::string worst_frame;
  double tolerance = 0.0;
  bool passed = false;
};

/// config/robot/alma_c.urdf of the source tree this was built from (the `alma bench model` default).
std::string DefaultAlmaCUrdf();

BulletCheckResult CheckAgainstBullet(const std::string& urdf_path, const BulletCheckOptions& options);

}  // namespace alma::model
