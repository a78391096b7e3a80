// Planner node kinematics with analytic derivatives (see centroidal_kinematics.hpp).
//
// Perturbing joint k by its tangent twist xi = S_k moves the subtree of k rigidly with v fixed, so
// dI_i = xi x* I_i - I_i xi x and dV_i = xi x (V_i - V_parent(k)) for i in the subtree. Hence
//   d h_O / dq_k = xi x* Hc_k - Ic_k (xi x V_parent(k)),
// with Hc_k, Ic_k the momentum and inertia of the subtree of k about the world origin. A base perturbation
// (world-frame, q (+) dq) moves the whole tree with xi = S_b e_k while v_B, omega stay fixed: the base twist then
// changes by dV_0 = [dr_IB x omega; 0], which adds Ic_0 dV_0 to the momentum derivative.
#include "alma/model/centroidal_kinematics.hpp"

#include "alma/model/algorithms.hpp"

namespace alma::model {
namespace {

inline Eigen::Matrix3d Skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d K;
  K << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return K;
}

inline Vector6<double> MotionCross(const Vector6<double>& a, const Vector6<double>& b) {
  Vector6<double> out;
  out.head<3>() = a.tail<3>().cross(b.head<3>()) + a.head<3>().cross(b.tail<3>());
  out.tail<3>() = a.tail<3>().cross(b.tail<3>());
  return out;
}

inline Vector6<double> ForceCross(const Vector6<double>& a, const Vector6<double>& f) {
  Vector6<double> out;
  out.head<3>() = a.tail<3>().cross(f.head<3>());
  out.tail<3>() = a.tail<3>().cross(f.tail<3>()) + a.head<3>().cross(f.head<3>());
  return out;
}

inline Vector6<double> BaseColumn(const Eigen::Vector3d& r, int k) {
  Vector6<double> out = Vector6<double>::Zero();
  if (k < 3) {
    out[k] = 1.0;
  } else {
    out.head<3>() = r.cross(Eigen::Vector3d::Unit(k - 3));
    out[k] = 1.0;
  }
  return out;
}

}  // namespace

CentroidalKinematics::CentroidalKinematics(const Model& model, std::vector<std::string> frame_names)
    : model_(&model), frame_names_(std::move(frame_names)), data_(model) {
  for (const auto& name : frame_names_) frame_indices_.push_back(model.FrameIndex(name));
  momentum_.assign(model.num_bodies(), Vector6<double>::Zero());
}

CentroidalKinematicsDerivatives CentroidalKinematics::MakeOutput() const {
  const int nv = model_->nv();
  const size_t nf = frame_indices_.size();
  CentroidalKinematicsDerivatives out;
  out.A = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, nv);
  out.dh_dq = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, nv);
  out.com.setZero();
  out.dcom_dq = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, nv);
  out.frame_position.assign(nf, Eigen::Vector3d::Zero());
  out.frame_jacobian.assign(nf, Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, nv));
  out.frame_dvel_dq.assign(nf, Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, nv));
  out.frame_rotation.assign(nf, Eigen::Matrix3d::Identity());
  out.frame_angular_jacobian.assign(nf, Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, nv));
  out.frame_velocity.assign(nf, Eigen::Vector3d::Zero());
  return out;
}

void CentroidalKinematics::Compute(const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                                   CentroidalKinematicsDerivatives& out) {
  const Model& model = *model_;
  Data<double>& d = data_;
  ForwardKinematics(model, d, q, v);
  const auto& bodies = model.bodies();
  const int nb = model.num_bodies();
  const bool fb = model.floating_base();
  const Eigen::Vector3d& rB = d.base_position;

  // Subtree inertias and momenta about the world origin.
  for (int i = 0; i < nb; ++i) {
    d.composite[i] = d.inertia[i];
    momentum_[i] = d.inertia[i] * d.velocity[i];
  }
  for (int i = nb - 1; i > 0; --i) {
    d.composite[bodies[i].parent] += d.composite[i];
    momentum_[bodies[i].parent] += momentum_[i];
  }
  const SpatialInertia<double>& Ic0 = d.composite[0];
  const double mass = Ic0.m;
  out.com = Ic0.h / mass;
  const Eigen::Vector3d& c = out.com;
  const Vector6<double>& H0 = momentum_[0];

  // A_O (about the origin) and d h_O / dq, column by column; shifted to the CoM below.
  Vector6<double> dV0 = Vector6<double>::Zero();
  const Eigen::Vector3d w = fb ? Eigen::Vector3d(v.segment<3>(3)) : Eigen::Vector3d::Zero();
  if (fb) {
    for (int k = 0; k < 6; ++k) {
      const Vector6<double> xi = BaseColumn(rB, k);
      out.A.col(k) = Ic0 * xi;
      Vector6<double> dh = ForceCross(xi, H0) - Ic0 * MotionCross(xi, d.velocity[0]);
      if (k < 3) {  // dr_IB = e_k changes the base twist by [e_k x omega; 0]
        dV0.head<3>() = Eigen::Vector3d::Unit(k).cross(w);
        dh += Ic0 * dV0;
      }
      out.dh_dq.col(k) = dh;
    }
  }
  for (int i = 1; i < nb; ++i) {
    const int col = bodies[i].idx_v;
    const Vector6<double>& xi = d.joint_twist[i];
    out.A.col(col) = d.composite[i] * xi;
    out.dh_dq.col(col) =
        ForceCross(xi, momentum_[i]) - d.composite[i] * MotionCross(xi, d.velocity[bodies[i].parent]);
  }
  const Eigen::Vector3d h_lin = H0.head<3>();
  out.h.head<3>() = h_lin;
  out.h.tail<3>() = H0.tail<3>() - c.cross(h_lin);
  const int nv = model.nv();
  for (int col = 0; col < nv; ++col) {
    const Eigen::Vector3d f = out.A.col(col).head<3>();
    out.A.col(col).tail<3>() -= c.cross(f);
    const Eigen::Vector3d dc = f / mass;
    out.dcom_dq.col(col) = dc;
    const Eigen::Vector3d df = out.dh_dq.col(col).head<3>();
    out.dh_dq.col(col).tail<3>() -= dc.cross(h_lin) + c.cross(df);
  }

  // Frames.
  for (size_t n = 0; n < frame_indices_.size(); ++n) {
    const int fi = frame_indices_[n];
    const int body = model.frames()[fi].body;
    const Eigen::Vector3d& p = d.frame_position[fi];
    const Vector6<double>& Vb = d.velocity[body];
    out.frame_position[n] = p;
    out.frame_rotation[n] = d.frame_rotation[fi];
    const Eigen::Vector3d wb = Vb.tail<3>();
    out.frame_velocity[n] = Vb.head<3>() + wb.cross(p);
    auto& Jl = out.frame_jacobian[n];
    auto& Ja = out.frame_angular_jacobian[n];
    auto& Dv = out.frame_dvel_dq[n];
    Jl.setZero();
    Ja.setZero();
    Dv.setZero();
    if (fb) {
      Jl.leftCols<3>().setIdentity();
      Jl.middleCols<3>(3) = -Skew(p - rB);
      Ja.middleCols<3>(3).setIdentity();
      for (int k = 0; k < 6; ++k) {
        const Vector6<double> xi = BaseColumn(rB, k);
        Vector6<double> dV = MotionCross(xi, Vb - d.velocity[0]);
        if (k < 3) dV.head<3>() += Eigen::Vector3d::Unit(k).cross(w);
        const Eigen::Vector3d dp = xi.head<3>() + xi.tail<3>().cross(p);
        Dv.col(k) = dV.head<3>() + dV.tail<3>().cross(p) + wb.cross(dp);
      }
    }
    for (int k : model.Support(body)) {
      const int col = bodies[k].idx_v;
      const Vector6<double>& xi = d.joint_twist[k];
      const Eigen::Vector3d dp = xi.head<3>() + xi.tail<3>().cross(p);
      Jl.col(col) = dp;
      Ja.col(col) = xi.tail<3>();
      const Vector6<double> dV = MotionCross(xi, Vb - d.velocity[bodies[k].parent]);
      Dv.col(col) = dV.head<3>() + dV.tail<3>().cross(p) + wb.cross(dp);
    }
  }
}

}  // namespace alma::model
