// Cross-check of alma_model against Bullet (see bullet_check.hpp).
#include "bullet_check.hpp"

#include <BulletDynamics/Featherstone/btMultiBody.h>

#include <algorithm>
#include <random>

#include "alma/model/algorithms.hpp"
#include "alma/paths/data_dir.hpp"
#include "alma/sim/bullet_robot.hpp"

namespace alma::model {
namespace {

double Rel(const Eigen::MatrixXd& ours, const Eigen::MatrixXd& ref, double floor = 1e-12) {
  return (ours - ref).cwiseAbs().maxCoeff() / std::max(ref.cwiseAbs().maxCoeff(), floor);
}

Eigen::Vector3d E(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

/// Centroidal momentum from Bullet's own per-body velocities, masses and principal inertias.
Eigen::Matrix<double, 6, 1> BulletMomentum(const btMultiBody& mb, const Eigen::Vector3d& com) {
  const int n = mb.getNumLinks();
  btAlignedObjectArray<btVector3> omega, vel;
  omega.resize(n + 1);
  vel.resize(n + 1);
  mb.compTreeLinkVelocities(&omega[0], &vel[0]);  // body-local (CoM, principal axes) frames
  Eigen::Matrix<double, 6, 1> h = Eigen::Matrix<double, 6, 1>::Zero();
  for (int i = -1; i < n; ++i) {
    const double m = i < 0 ? mb.getBaseMass() : mb.getLinkMass(i);
    const btVector3 inertia = i < 0 ? mb.getBaseInertia() : mb.getLinkInertia(i);
    const Eigen::Vector3d w_local = E(omega[i + 1]);
    const Eigen::Vector3d p_world = E(mb.localDirToWorld(i, m * vel[i + 1]));
    const Eigen::Vector3d L_world =
        E(mb.localDirToWorld(i, btVector3(inertia.x() * w_local.x(), inertia.y() * w_local.y(),
                                          inertia.z() * w_local.z())));
    const Eigen::Vector3d c_world = E(mb.localPosToWorld(i, btVector3(0, 0, 0)));
    h.head<3>() += p_world;
    h.tail<3>() += (c_world - com).cross(p_world) + L_world;
  }
  return h;
}

}  // namespace

std::string DefaultAlmaCUrdf() { return alma::paths::DefaultRobotUrdf(); }

BulletCheckResult CheckAgainstBullet(const std::string& urdf_path, const BulletCheckOptions& options) {
  ModelOptions mo;
  mo.floating_base = options.floating_base;
  const Model model = Model::FromUrdfFile(urdf_path, mo);
  sim::BulletRobotOptions bo;
  bo.floating_base = options.floating_base;
  bo.collision_shapes = false;
  bo.gravity_z = model.gravity().z();
  auto bullet = sim::BulletRobot::FromUrdfFile(urdf_path, bo);
  if (bullet->nv() != model.nv() || bullet->nq() != model.nq()) {
    throw ModelError(model.source() + ": Bullet and alma_model disagree on the dimensions (nv " +
                     std::to_string(bullet->nv()) + " vs " + std::to_string(model.nv()) + ")");
  }
  bullet->SetJointOrder(model.joint_names());
  Data<double> data(model);
  BulletCheckResult r;
  r.nq = model.nq();
  r.nv = model.nv();
  r.tolerance = options.tolerance;
  std::mt19937 rng(options.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd v(model.nv()), tau(model.nv()), vdot(model.nv());
  for (int s = 0; s < options.samples; ++s) {
    const Eigen::VectorXd q = RandomConfiguration(model, rng);
    for (int k = 0; k < model.nv(); ++k) v[k] = 2.0 * u(rng);
    for (int k = 0; k < model.nv(); ++k) tau[k] = 20.0 * u(rng);
    r.mass_matrix = std::max(r.mass_matrix, Rel(Crba(model, data, q), bullet->MassMatrix(q)));
    r.nonlinear_effects =
        std::max(r.nonlinear_effects, Rel(NonlinearEffects(model, data, q, v), bullet->NonlinearEffects(q, v)));
    bullet->ForwardDynamics(q, v, tau, vdot);
    r.forward_dynamics = std::max(r.forward_dynamics, Rel(ForwardDynamics(model, data, q, v, tau), vdot));
    bullet->SetState(q, v);
    CentroidalMomentumMatrix(model, data, q);
    for (size_t f = 0; f < model.frames().size(); ++f) {
      const auto& name = model.frames()[f].name;
      const Eigen::Isometry3d T = bullet->FramePose(name);
      const double ep = (data.frame_position[f] - T.translation()).cwiseAbs().maxCoeff() /
                        std::max(1.0, T.translation().cwiseAbs().maxCoeff());
      const double er = (data.frame_rotation[f] - T.linear()).cwiseAbs().maxCoeff();
      if (ep > r.frame_position) {
        r.frame_position = ep;
        r.worst_frame = name;
      }
      r.frame_rotation = std::max(r.frame_rotation, er);
    }
    const Eigen::Vector3d com = bullet->CenterOfMass();
    r.center_of_mass =
        std::max(r.center_of_mass, (data.com - com).cwiseAbs().maxCoeff() / std::max(1.0, com.cwiseAbs().maxCoeff()));
    r.cmm = std::max(r.cmm, Rel(data.Ag * v, BulletMomentum(bullet->MultiBody(), com)));
    ++r.samples;
  }
  const double worst = std::max({r.mass_matrix, r.nonlinear_effects, r.forward_dynamics, r.frame_position,
                                 r.frame_rotation, r.center_of_mass, r.cmm});
  r.passed = r.samples > 0 && worst <= options.tolerance;
  return r;
}

}  // namespace alma::model
