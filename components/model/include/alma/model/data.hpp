#pragma once
// Per-algorithm workspace for the model algorithms, templated on the scalar (double or AdScalar).
// All storage is sized at construction; the algorithms write into it without allocating.
#include <Eigen/Core>

#include <vector>

#include "alma/model/model.hpp"

namespace alma::model {

template <typename S>
using Vector3 = Eigen::Matrix<S, 3, 1>;
template <typename S>
using Vector6 = Eigen::Matrix<S, 6, 1>;
template <typename S>
using Matrix3 = Eigen::Matrix<S, 3, 3>;
template <typename S>
using VectorX = Eigen::Matrix<S, Eigen::Dynamic, 1>;
template <typename S>
using MatrixX = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <typename S>
using Matrix6X = Eigen::Matrix<S, 6, Eigen::Dynamic>;
template <typename S>
using Matrix3X = Eigen::Matrix<S, 3, Eigen::Dynamic>;

/// Rigid-body inertia expressed in I about the world origin: mass m, first moment h = m c, rotational
/// inertia I_O about the origin. Maps a twist [v_O; omega] to the momentum [m v_O + omega x h; h x v_O + I_O omega].
template <typename S>
struct SpatialInertia {
  S m;
  Vector3<S> h;
  Matrix3<S> I;
  void SetZero() {
    m = S(0.0);
    h.setZero();
    I.setZero();
  }
  Vector6<S> operator*(const Vector6<S>& twist) const {
    Vector6<S> f;
    const auto v = twist.template head<3>();
    const auto w = twist.template tail<3>();
    f.template head<3>() = m * v + w.cross(h);
    f.template tail<3>() = h.cross(v) + I * w;
    return f;
  }
  SpatialInertia& operator+=(const SpatialInertia& o) {
    m += o.m;
    h += o.h;
    I += o.I;
    return *this;
  }
};

/// Workspace. Spatial vectors are world-aligned and about the world origin, linear part first:
/// twists [v_O; omega], wrenches [f; n_O]. Body i's joint axis as a twist is S[i] (6).
template <typename S>
struct Data {
  explicit Data(const Model& model);

  // Kinematics (ForwardKinematics): body poses R_IB_i, r_IB_i; joint twists; frame poses.
  std::vector<Matrix3<S>> body_rotation;
  std::vector<Vector3<S>> body_position;
  std::vector<Vector6<S>> joint_twist;   ///< S_i for bodies 1..nb-1 (unit joint motion, world origin)
  std::vector<SpatialInertia<S>> inertia;  ///< body inertias in I about the origin
  std::vector<Matrix3<S>> frame_rotation;  ///< R_IF for every frame
  std::vector<Vector3<S>> frame_position;  ///< r_IF for every frame
  // Velocities and bias accelerations (ForwardKinematics with v), recursion scratch.
  std::vector<Vector6<S>> velocity;      ///< body twists
  std::vector<Vector6<S>> acceleration;  ///< spatial accelerations (bias: vdot = 0, no gravity, after FK(q, v))
  std::vector<Vector6<S>> force;
  std::vector<SpatialInertia<S>> composite;  ///< subtree inertias (CRBA, CMM)
  Matrix3<S> base_rotation;                  ///< R_IB of the floating base (identity for a fixed base)
  Vector3<S> base_position;

  // Results.
  MatrixX<S> M;         ///< nv x nv joint-space mass matrix (CRBA)
  VectorX<S> tau;       ///< nv, RNEA output
  VectorX<S> nle;       ///< nv, b(q, v)
  VectorX<S> gravity;   ///< nv, g(q)
  VectorX<S> ddq;       ///< nv, forward dynamics output
  Matrix6X<S> Ag;       ///< 6 x nv centroidal momentum matrix about the CoM (2.6)
  Vector6<S> hg;        ///< centroidal momentum [linear; angular about CoM]
  Vector3<S> com;       ///< CoM in I
  Matrix3X<S> Jcom;     ///< 3 x nv
  Matrix6X<S> J;        ///< 6 x nv scratch for one frame Jacobian
  VectorX<S> zero_nv;   ///< nv zeros
  MatrixX<S> llt_matrix;  ///< nv x nv Cholesky factor storage (ForwardDynamics)
};

}  // namespace alma::model
