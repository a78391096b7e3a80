#pragma once
// Rigid-body algorithms on Model/Data, templated on the scalar and explicitly instantiated for double and
// AdScalar (alma/model/autodiff.hpp). Conventions: docs/notation.md (q, v, world-aligned Jacobians, h = A(q) v).
// Each function allocates nothing once Data is constructed (for AdScalar: fixed-capacity derivatives).
#include <random>

#include "alma/model/data.hpp"

namespace alma::model {

/// Body and frame poses R_IF, r_IF for every frame; joint twists; body inertias in I. q: nq.
template <typename S>
void ForwardKinematics(const Model& model, Data<S>& data, const VectorX<S>& q);
/// As above, plus body twists and bias accelerations (vdot = 0, no gravity). v: nv.
template <typename S>
void ForwardKinematics(const Model& model, Data<S>& data, const VectorX<S>& q, const VectorX<S>& v);

/// World-aligned 6 x nv Jacobian of a frame (rows 0-2: velocity of its origin in I; 3-5: omega in I):
/// [v_F; omega_F] = J_F(q) v. Requires ForwardKinematics(q). J must be 6 x nv.
template <typename S>
void FrameJacobian(const Model& model, const Data<S>& data, int frame, Matrix6X<S>& J);
/// [v_F; omega_F] = J_F v (6), world-aligned. Requires ForwardKinematics(q, v).
template <typename S>
Vector6<S> FrameVelocity(const Model& model, const Data<S>& data, int frame);
/// Classical acceleration bias Jdot_F v = [a_F; omegadot_F] at vdot = 0 (6). Requires ForwardKinematics(q, v).
template <typename S>
Vector6<S> FrameClassicalAccelerationBias(const Model& model, const Data<S>& data, int frame);

/// Centre of mass r_IG (data.com). Runs ForwardKinematics(q).
template <typename S>
const Vector3<S>& CenterOfMass(const Model& model, Data<S>& data, const VectorX<S>& q);
/// CoM Jacobian (3 x nv, data.Jcom): rdot_IG = Jcom v. Runs CentroidalMomentumMatrix.
template <typename S>
const Matrix3X<S>& CenterOfMassJacobian(const Model& model, Data<S>& data, const VectorX<S>& q);
/// Centroidal momentum matrix A(q) = [A_b | A_j] (6 x nv, data.Ag): h_com = A(q) v about the CoM in I (2.6).
/// Also sets data.com and data.Jcom. Runs ForwardKinematics(q).
template <typename S>
const Matrix6X<S>& CentroidalMomentumMatrix(const Model& model, Data<S>& data, const VectorX<S>& q);

/// Joint-space mass matrix M(q) (nv x nv, data.M), composite-rigid-body algorithm. Runs ForwardKinematics(q).
template <typename S>
const MatrixX<S>& Crba(const Model& model, Data<S>& data, const VectorX<S>& q);
/// Inverse dynamics tau = M(q) a + b(q, v) with gravity (nv, data.tau), recursive Newton-Euler.
template <typename S>
const VectorX<S>& Rnea(const Model& model, Data<S>& data, const VectorX<S>& q, const VectorX<S>& v,
                       const VectorX<S>& a);
/// b(q, v): Coriolis, centrifugal and gravity terms (nv, data.nle).
template <typename S>
const VectorX<S>& NonlinearEffects(const Model& model, Data<S>& data, const VectorX<S>& q, const VectorX<S>& v);
/// g(q): gravity terms (nv, data.gravity).
template <typename S>
const VectorX<S>& Gravity(const Model& model, Data<S>& data, const VectorX<S>& q);
/// vdot = M^-1 (tau - b) (nv, data.ddq); tau is the generalized force (nv; zero rows for the base are
/// unactuated only if the caller sets them so).
template <typename S>
const VectorX<S>& ForwardDynamics(const Model& model, Data<S>& data, const VectorX<S>& q, const VectorX<S>& v,
                                  const VectorX<S>& tau);

/// q (+) dq = [r + dq_0:3, exp(dq_3:6) * R (world-frame rotation), q_j + dq_6:] (fixed base: q + dq).
/// out must have size nq (it may alias nothing).
template <typename S>
void Integrate(const Model& model, const VectorX<S>& q, const VectorX<S>& dq, VectorX<S>& out);

/// A random configuration: base position in [-1, 1]^3, uniform orientation, joints uniform within their
/// limits (within [-pi, pi] where a joint has none). Double only.
Eigen::VectorXd RandomConfiguration(const Model& model, std::mt19937& rng);

}  // namespace alma::model
