#pragma once
// Template definitions of alma/model/algorithms.hpp. Included only by the instantiation units
// (algorithms_double.cpp, algorithms_ad.cpp) so that the heavy templates compile in few translation units.
//
// Spatial algebra in world axes about the world origin (Featherstone, "Rigid Body Dynamics Algorithms",
// ch. 2-7, written in the ground frame): twists [v_O; omega], wrenches [f; n_O]. A 1-DoF joint of body i has the
// world twist S_i; then V_i = V_parent + S_i qd_i and every quantity is expressed in one frame, so composite
// inertias are plain sums. The floating base with v = [v_B; omega] (docs/notation.md) has the 6 x 6 twist map
// S_b = [[1, [r_IB]x], [0, 1]].
#include <Eigen/Cholesky>
#include <cmath>

#include "alma/model/algorithms.hpp"

namespace alma::model {
namespace detail {

template <typename S>
inline Matrix3<S> Skew(const Vector3<S>& w) {
  Matrix3<S> K;
  K << S(0.0), -w.z(), w.y(), w.z(), S(0.0), -w.x(), -w.y(), w.x(), S(0.0);
  return K;
}

/// Motion cross product a x b (twists).
template <typename S>
inline Vector6<S> MotionCross(const Vector6<S>& a, const Vector6<S>& b) {
  Vector6<S> out;
  const Vector3<S> av = a.template head<3>(), aw = a.template tail<3>();
  const Vector3<S> bv = b.template head<3>(), bw = b.template tail<3>();
  out.template head<3>() = aw.cross(bv) + av.cross(bw);
  out.template tail<3>() = aw.cross(bw);
  return out;
}

/// Force cross product a x* f (twist a, wrench f).
template <typename S>
inline Vector6<S> ForceCross(const Vector6<S>& a, const Vector6<S>& f) {
  Vector6<S> out;
  const Vector3<S> av = a.template head<3>(), aw = a.template tail<3>();
  const Vector3<S> ff = f.template head<3>(), fn = f.template tail<3>();
  out.template head<3>() = aw.cross(ff);
  out.template tail<3>() = aw.cross(fn) + av.cross(ff);
  return out;
}

/// Rotation matrix of a unit quaternion given as (x, y, z, w).
template <typename S>
inline Matrix3<S> QuaternionToRotation(const S& x, const S& y, const S& z, const S& w) {
  using std::sqrt;
  const S n = sqrt(x * x + y * y + z * z + w * w);
  const S qx = x / n, qy = y / n, qz = z / n, qw = w / n;
  Matrix3<S> R;
  R(0, 0) = S(1.0) - S(2.0) * (qy * qy + qz * qz);
  R(0, 1) = S(2.0) * (qx * qy - qz * qw);
  R(0, 2) = S(2.0) * (qx * qz + qy * qw);
  R(1, 0) = S(2.0) * (qx * qy + qz * qw);
  R(1, 1) = S(1.0) - S(2.0) * (qx * qx + qz * qz);
  R(1, 2) = S(2.0) * (qy * qz - qx * qw);
  R(2, 0) = S(2.0) * (qx * qz - qy * qw);
  R(2, 1) = S(2.0) * (qy * qz + qx * qw);
  R(2, 2) = S(1.0) - S(2.0) * (qx * qx + qy * qy);
  return R;
}

/// Base generalized force S_b^T F = [f; n_O - r_IB x f] (the wrench about the base origin).
template <typename S>
inline Vector6<S> BaseTransposeTimes(const Vector3<S>& r_IB, const Vector6<S>& F) {
  Vector6<S> out;
  out.template head<3>() = F.template head<3>();
  out.template tail<3>() = F.template tail<3>() - r_IB.cross(F.template head<3>());
  return out;
}

/// Base twist S_b [v_B; omega] = [v_B + r_IB x omega; omega].
template <typename S>
inline Vector6<S> BaseTwist(const Vector3<S>& r_IB, const Vector3<S>& v_B, const Vector3<S>& w) {
  Vector6<S> out;
  out.template head<3>() = v_B + r_IB.cross(w);
  out.template tail<3>() = w;
  return out;
}

template <typename S>
inline Vector6<S> BaseColumn(const Vector3<S>& r_IB, int k) {
  Vector6<S> out = Vector6<S>::Zero();
  if (k < 3) {
    out[k] = S(1.0);
  } else {
    Vector3<S> e = Vector3<S>::Zero();
    e[k - 3] = S(1.0);
    out.template head<3>() = r_IB.cross(e);
    out[k] = S(1.0);
  }
  return out;
}

}  // namespace detail

template <typename S>
Data<S>::Data(const Model& model) {
  const int nb = model.num_bodies();
  const int nf = static_cast<int>(model.frames().size());
  const int nv = model.nv();
  body_rotation.assign(nb, Matrix3<S>::Identity());
  body_position.assign(nb, Vector3<S>::Zero());
  joint_twist.assign(nb, Vector6<S>::Zero());
  SpatialInertia<S> zero;
  zero.SetZero();
  inertia.assign(nb, zero);
  composite.assign(nb, zero);
  frame_rotation.assign(nf, Matrix3<S>::Identity());
  frame_position.assign(nf, Vector3<S>::Zero());
  velocity.assign(nb, Vector6<S>::Zero());
  acceleration.assign(nb, Vector6<S>::Zero());
  force.assign(nb, Vector6<S>::Zero());
  base_rotation.setIdentity();
  base_position.setZero();
  M = MatrixX<S>::Zero(nv, nv);
  tau = VectorX<S>::Zero(nv);
  nle = VectorX<S>::Zero(nv);
  gravity = VectorX<S>::Zero(nv);
  ddq = VectorX<S>::Zero(nv);
  Ag = Matrix6X<S>::Zero(6, nv);
  hg.setZero();
  com.setZero();
  Jcom = Matrix3X<S>::Zero(3, nv);
  J = Matrix6X<S>::Zero(6, nv);
  zero_nv = VectorX<S>::Zero(nv);
  llt_matrix = MatrixX<S>::Zero(nv, nv);
}

template <typename S>
void ForwardKinematics(const Model& model, Data<S>& data, const VectorX<S>& q) {
  using std::cos;
  using std::sin;
  const auto& bodies = model.bodies();
  const int nb = model.num_bodies();
  if (model.floating_base()) {
    data.base_position = q.template head<3>();
    data.base_rotation = detail::QuaternionToRotation<S>(q[3], q[4], q[5], q[6]);
  } else {
    data.base_position.setZero();
    data.base_rotation.setIdentity();
  }
  data.body_rotation[0] = data.base_rotation;
  data.body_position[0] = data.base_position;
  for (int i = 1; i < nb; ++i) {
    const Body& b = bodies[i];
    const Matrix3<S>& Rp = data.body_rotation[b.parent];
    const Vector3<S>& pp = data.body_position[b.parent];
    const Matrix3<S> R_joint_frame = Rp * b.placement_rotation.template cast<S>();
    const Vector3<S> p_joint = pp + Rp * b.placement_translation.template cast<S>();
    const Vector3<S> axis_world = R_joint_frame * b.axis.template cast<S>();
    const S qi = q[b.idx_q];
    if (b.type == JointType::kRevolute) {
      // Rodrigues: R(q) = 1 + sin q [a]x + (1 - cos q) [a]x^2 (a in the joint frame).
      const Matrix3<S> K = detail::Skew<S>(b.axis.template cast<S>());
      const Matrix3<S> Rj = Matrix3<S>::Identity() + sin(qi) * K + (S(1.0) - cos(qi)) * (K * K);
      data.body_rotation[i] = R_joint_frame * Rj;
      data.body_position[i] = p_joint;
      data.joint_twist[i].template head<3>() = p_joint.cross(axis_world);
      data.joint_twist[i].template tail<3>() = axis_world;
    } else {
      data.body_rotation[i] = R_joint_frame;
      data.body_position[i] = p_joint + axis_world * qi;
      data.joint_twist[i].template head<3>() = axis_world;
      data.joint_twist[i].template tail<3>().setZero();
    }
  }
  for (int i = 0; i < nb; ++i) {
    const Body& b = bodies[i];
    const Matrix3<S>& R = data.body_rotation[i];
    const Vector3<S> c = data.body_position[i] + R * b.com.template cast<S>();
    const S m = S(b.mass);
    SpatialInertia<S>& I = data.inertia[i];
    I.m = m;
    I.h = m * c;
    I.I = R * b.inertia.template cast<S>() * R.transpose() +
          m * (c.squaredNorm() * Matrix3<S>::Identity() - c * c.transpose());
  }
  const auto& frames = model.frames();
  for (size_t f = 0; f < frames.size(); ++f) {
    const Frame& fr = frames[f];
    const Matrix3<S>& R = data.body_rotation[fr.body];
    data.frame_rotation[f] = R * fr.rotation.template cast<S>();
    data.frame_position[f] = data.body_position[fr.body] + R * fr.translation.template cast<S>();
  }
}

template <typename S>
void ForwardKinematics(const Model& model, Data<S>& data, const VectorX<S>& q, const VectorX<S>& v) {
  ForwardKinematics(model, data, q);
  const auto& bodies = model.bodies();
  const int nb = model.num_bodies();
  if (model.floating_base()) {
    const Vector3<S> vb = v.template head<3>();
    const Vector3<S> w = v.template segment<3>(3);
    data.velocity[0] = detail::BaseTwist<S>(data.base_position, vb, w);
    // d/dt (S_b) v_b = [v_B x omega; 0].
    data.acceleration[0].template head<3>() = vb.cross(w);
    data.acceleration[0].template tail<3>().setZero();
  } else {
    data.velocity[0].setZero();
    data.acceleration[0].setZero();
  }
  for (int i = 1; i < nb; ++i) {
    const Body& b = bodies[i];
    const S qd = v[b.idx_v];
    data.velocity[i] = data.velocity[b.parent] + data.joint_twist[i] * qd;
    data.acceleration[i] =
        data.acceleration[b.parent] + detail::MotionCross<S>(data.velocity[b.parent], data.joint_twist[i]) * qd;
  }
}

template <typename S>
void FrameJacobian(const Model& model, const Data<S>& data, int frame, Matrix6X<S>& J) {
  const Frame& fr = model.frames()[frame];
  const Vector3<S>& p = data.frame_position[frame];
  J.setZero();
  if (model.floating_base()) {
    J.template block<3, 3>(0, 0).setIdentity();
    J.template block<3, 3>(0, 3) = -detail::Skew<S>(Vector3<S>(p - data.base_position));
    J.template block<3, 3>(3, 3).setIdentity();
  }
  for (int k : model.Support(fr.body)) {
    const Vector6<S>& Sk = data.joint_twist[k];
    const int col = model.bodies()[k].idx_v;
    J.col(col).template head<3>() = Sk.template head<3>() + Sk.template tail<3>().cross(p);
    J.col(col).template tail<3>() = Sk.template tail<3>();
  }
}

template <typename S>
Vector6<S> FrameVelocity(const Model& model, const Data<S>& data, int frame) {
  const Frame& fr = model.frames()[frame];
  const Vector6<S>& V = data.velocity[fr.body];
  const Vector3<S>& p = data.frame_position[frame];
  Vector6<S> out;
  out.template head<3>() = V.template head<3>() + V.template tail<3>().cross(p);
  out.template tail<3>() = V.template tail<3>();
  return out;
}

template <typename S>
Vector6<S> FrameClassicalAccelerationBias(const Model& model, const Data<S>& data, int frame) {
  const Frame& fr = model.frames()[frame];
  const Vector6<S>& V = data.velocity[fr.body];
  const Vector6<S>& A = data.acceleration[fr.body];
  const Vector3<S>& p = data.frame_position[frame];
  const Vector3<S> w = V.template tail<3>();
  const Vector3<S> vp = V.template head<3>() + w.cross(p);
  Vector6<S> out;
  // Classical acceleration of a body point: a_O + omegadot x p + omega x v_p.
  out.template head<3>() = A.template head<3>() + A.template tail<3>().cross(p) + w.cross(vp);
  out.template tail<3>() = A.template tail<3>();
  return out;
}

namespace detail {
template <typename S>
void CompositeInertias(const Model& model, Data<S>& data) {
  const int nb = model.num_bodies();
  for (int i = 0; i < nb; ++i) data.composite[i] = data.inertia[i];
  for (int i = nb - 1; i > 0; --i) data.composite[model.bodies()[i].parent] += data.composite[i];
}
}  // namespace detail

template <typename S>
const Matrix6X<S>& CentroidalMomentumMatrix(const Model& model, Data<S>& data, const VectorX<S>& q) {
  ForwardKinematics(model, data, q);
  detail::CompositeInertias(model, data);
  const int nb = model.num_bodies();
  const SpatialInertia<S>& Ic0 = data.composite[0];
  data.com = Ic0.h / Ic0.m;
  // Momentum about the world origin: column k is Ic_k S_k (the subtree of k moves with S_k).
  if (model.floating_base()) {
    for (int k = 0; k < 6; ++k) data.Ag.col(k) = Ic0 * detail::BaseColumn<S>(data.base_position, k);
  }
  for (int i = 1; i < nb; ++i) {
    data.Ag.col(model.bodies()[i].idx_v) = data.composite[i] * data.joint_twist[i];
  }
  // Shift the angular rows to the CoM: n_G = n_O - r_IG x f.
  for (int c = 0; c < model.nv(); ++c) {
    const Vector3<S> f = data.Ag.col(c).template head<3>();
    data.Ag.col(c).template tail<3>() -= data.com.cross(f);
  }
  data.Jcom = data.Ag.template topRows<3>() / Ic0.m;
  return data.Ag;
}

template <typename S>
const Vector3<S>& CenterOfMass(const Model& model, Data<S>& data, const VectorX<S>& q) {
  ForwardKinematics(model, data, q);
  S m(0.0);
  Vector3<S> h = Vector3<S>::Zero();
  for (int i = 0; i < model.num_bodies(); ++i) {
    m += data.inertia[i].m;
    h += data.inertia[i].h;
  }
  data.com = h / m;
  return data.com;
}

template <typename S>
const Matrix3X<S>& CenterOfMassJacobian(const Model& model, Data<S>& data, const VectorX<S>& q) {
  CentroidalMomentumMatrix(model, data, q);
  return data.Jcom;
}

template <typename S>
const MatrixX<S>& Crba(const Model& model, Data<S>& data, const VectorX<S>& q) {
  ForwardKinematics(model, data, q);
  detail::CompositeInertias(model, data);
  const auto& bodies = model.bodies();
  const int nb = model.num_bodies();
  const bool fb = model.floating_base();
  data.M.setZero();  // joints in different branches are inertially decoupled
  for (int i = 1; i < nb; ++i) {
    const Vector6<S> F = data.composite[i] * data.joint_twist[i];
    const int ci = bodies[i].idx_v;
    for (int k : model.Support(i)) {
      const int ck = bodies[k].idx_v;
      data.M(ck, ci) = data.joint_twist[k].dot(F);
      data.M(ci, ck) = data.M(ck, ci);
    }
    if (fb) {
      const Vector6<S> Fb = detail::BaseTransposeTimes<S>(data.base_position, F);
      data.M.col(ci).template head<6>() = Fb;
      data.M.row(ci).template head<6>() = Fb.transpose();
    }
  }
  if (fb) {
    for (int k = 0; k < 6; ++k) {
      const Vector6<S> F = data.composite[0] * detail::BaseColumn<S>(data.base_position, k);
      data.M.col(k).template head<6>() = detail::BaseTransposeTimes<S>(data.base_position, F);
    }
  }
  return data.M;
}

template <typename S>
const VectorX<S>& Rnea(const Model& model, Data<S>& data, const VectorX<S>& q, const VectorX<S>& v,
                       const VectorX<S>& a) {
  ForwardKinematics(model, data, q);
  const auto& bodies = model.bodies();
  const int nb = model.num_bodies();
  Vector6<S> a_gravity;  // a uniform field acts like an upward acceleration of the world
  a_gravity.template head<3>() = -model.gravity().template cast<S>();
  a_gravity.template tail<3>().setZero();
  if (model.floating_base()) {
    const Vector3<S> vb = v.template head<3>();
    const Vector3<S> w = v.template segment<3>(3);
    const Vector3<S> ab = a.template head<3>();
    const Vector3<S> wd = a.template segment<3>(3);
    data.velocity[0] = detail::BaseTwist<S>(data.base_position, vb, w);
    // d/dt [v_B + r x omega; omega] = [a_B + v_B x omega + r x omegadot; omegadot].
    data.acceleration[0].template head<3>() = ab + vb.cross(w) + data.base_position.cross(wd);
    data.acceleration[0].template tail<3>() = wd;
    data.acceleration[0] += a_gravity;
  } else {
    data.velocity[0].setZero();
    data.acceleration[0] = a_gravity;
  }
  for (int i = 1; i < nb; ++i) {
    const Body& b = bodies[i];
    const S qd = v[b.idx_v];
    const Vector6<S>& Si = data.joint_twist[i];
    data.velocity[i] = data.velocity[b.parent] + Si * qd;
    data.acceleration[i] =
        data.acceleration[b.parent] + Si * a[b.idx_v] + detail::MotionCross<S>(data.velocity[b.parent], Si) * qd;
  }
  for (int i = 0; i < nb; ++i) {
    const SpatialInertia<S>& I = data.inertia[i];
    data.force[i] = I * data.acceleration[i] + detail::ForceCross<S>(data.velocity[i], I * data.velocity[i]);
  }
  for (int i = nb - 1; i > 0; --i) {
    data.tau[bodies[i].idx_v] = data.joint_twist[i].dot(data.force[i]);
    data.force[bodies[i].parent] += data.force[i];
  }
  if (model.floating_base()) {
    data.tau.template head<6>() = detail::BaseTransposeTimes<S>(data.base_position, data.force[0]);
  }
  return data.tau;
}

template <typename S>
const VectorX<S>& NonlinearEffects(const Model& model, Data<S>& data, const VectorX<S>& q, const VectorX<S>& v) {
  Rnea(model, data, q, v, data.zero_nv);
  data.nle = data.tau;
  return data.nle;
}

template <typename S>
const VectorX<S>& Gravity(const Model& model, Data<S>& data, const VectorX<S>& q) {
  Rnea(model, data, q, data.zero_nv, data.zero_nv);
  data.gravity = data.tau;
  return data.gravity;
}

template <typename S>
const VectorX<S>& ForwardDynamics(const Model& model, Data<S>& data, const VectorX<S>& q, const VectorX<S>& v,
                                  const VectorX<S>& tau) {
  NonlinearEffects(model, data, q, v);
  Crba(model, data, q);
  data.llt_matrix = data.M;
  Eigen::LLT<Eigen::Ref<MatrixX<S>>> llt(data.llt_matrix);  // in place: no allocation
  data.ddq = tau - data.nle;
  llt.solveInPlace(data.ddq);
  return data.ddq;
}

template <typename S>
void Integrate(const Model& model, const VectorX<S>& q, const VectorX<S>& dq, VectorX<S>& out) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  if (!model.floating_base()) {
    out = q + dq;
    return;
  }
  out.template head<3>() = q.template head<3>() + dq.template head<3>();
  // Quaternion of exp(dtheta): [sin(t/2) dtheta/t, cos(t/2)], Taylor form near 0 (exact derivatives at 0).
  const Vector3<S> th = dq.template segment<3>(3);
  const S t2 = th.squaredNorm();
  S w, s;  // s = sin(t/2)/t
  if (t2 < S(1e-12)) {
    w = S(1.0) - t2 / S(8.0);
    s = S(0.5) - t2 / S(48.0);
  } else {
    const S t = sqrt(t2);
    w = cos(t / S(2.0));
    s = sin(t / S(2.0)) / t;
  }
  const Vector3<S> e = s * th;
  const Vector3<S> qv = q.template segment<3>(3);
  const S qw = q[6];
  // Left product exp(dtheta) * q (world-frame perturbation).
  const Vector3<S> rv = w * qv + qw * e + e.cross(qv);
  const S rw = w * qw - e.dot(qv);
  out.template segment<3>(3) = rv;
  out[6] = rw;
  const int nj = model.nj();
  out.tail(nj) = q.tail(nj) + dq.tail(nj);
}

}  // namespace alma::model

#define ALMA_MODEL_INSTANTIATE(S)                                                                              \
  template struct alma::model::Data<S>;                                                                        \
  template void alma::model::ForwardKinematics<S>(const Model&, Data<S>&, const VectorX<S>&);                  \
  template void alma::model::ForwardKinematics<S>(const Model&, Data<S>&, const VectorX<S>&, const VectorX<S>&); \
  template void alma::model::FrameJacobian<S>(const Model&, const Data<S>&, int, Matrix6X<S>&);                \
  template alma::model::Vector6<S> alma::model::FrameVelocity<S>(const Model&, const Data<S>&, int);           \
  template alma::model::Vector6<S> alma::model::FrameClassicalAccelerationBias<S>(const Model&, const Data<S>&, int); \
  template const alma::model::Vector3<S>& alma::model::CenterOfMass<S>(const Model&, Data<S>&, const VectorX<S>&); \
  template const alma::model::Matrix3X<S>& alma::model::CenterOfMassJacobian<S>(const Model&, Data<S>&,          \
                                                                               const VectorX<S>&);             \
  template const alma::model::Matrix6X<S>& alma::model::CentroidalMomentumMatrix<S>(const Model&, Data<S>&,      \
                                                                                   const VectorX<S>&);         \
  template const alma::model::MatrixX<S>& alma::model::Crba<S>(const Model&, Data<S>&, const VectorX<S>&);     \
  template const alma::model::VectorX<S>& alma::model::Rnea<S>(const Model&, Data<S>&, const VectorX<S>&,      \
                                                               const VectorX<S>&, const VectorX<S>&);          \
  template const alma::model::VectorX<S>& alma::model::NonlinearEffects<S>(const Model&, Data<S>&,             \
                                                                           const VectorX<S>&, const VectorX<S>&); \
  template const alma::model::VectorX<S>& alma::model::Gravity<S>(const Model&, Data<S>&, const VectorX<S>&);  \
  template const alma::model::VectorX<S>& alma::model::ForwardDynamics<S>(                                     \
      const Model&, Data<S>&, const VectorX<S>&, const VectorX<S>&, const VectorX<S>&);                        \
  template void alma::model::Integrate<S>(const Model&, const VectorX<S>&, const VectorX<S>&, VectorX<S>&);
