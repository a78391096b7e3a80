// Object models of the planner: values written once as templates, first derivatives by forward-mode AD
// (small fixed-capacity dual numbers: no heap allocation).
#include "alma/planner/object_models.hpp"

#include <unsupported/Eigen/AutoDiff>

#include <cmath>

namespace alma::planner {
namespace {

/// Fixed-size dual numbers (2 n + 9 variables): constants get zero derivatives of the full size, which Eigen's
/// AutoDiffScalar needs to combine them with variables.
template <int N>
using AdN = Eigen::AutoDiffScalar<Eigen::Matrix<double, N, 1>>;
using std::cos;
using std::sin;
using std::sqrt;
using std::tanh;

template <typename S>
using V3 = Eigen::Matrix<S, 3, 1>;

/// Outputs of one pair evaluation, templated so that the same code gives values (double) and derivatives (Ad).
template <typename S>
struct PairOut {
  S gap, gap_rate, normal_force;
  S generalized_force[PairQuantities::kMaxDof];
  S tangential_force[2];  ///< geometric objects: force components along the surface (frictionless contact)
  V3<S> frame;
};

// ---- door (n = 1) ----------------------------------------------------------------------------------------------
template <typename S>
void DoorPair(const DoorParameters& p, const S* q, const S* v, const V3<S>& r, const V3<S>& rdot, const V3<S>& f,
              PairOut<S>& out) {
  const S angle = S(p.yaw) - q[0];  // R_IO = Rz(yaw - theta)
  const V3<S> x_o(cos(angle), sin(angle), S(0));
  const V3<S> y_o(-sin(angle), cos(angle), S(0));
  const V3<S> d = r - p.hinge_position.cast<S>();
  // (2.13): distance from the contact point to the panel surface on the robot side.
  out.gap = y_o.dot(d) - S(0.5 * p.thickness);
  // d(y_O)/dtheta = x_O.
  out.gap_rate = v[0] * x_o.dot(d) + y_o.dot(rdot);
  out.normal_force = y_o.dot(f);  // (2.12)
  // (2.18): Q = -J_o^T f, J_o = omega_hat x d with omega_hat = -z.
  out.generalized_force[0] = -(f.x() * d.y() - f.y() * d.x());
  out.tangential_force[0] = x_o.dot(f);
  out.tangential_force[1] = f.z();
  out.frame = V3<S>(x_o.dot(d), y_o.dot(d), d.z());
}

// ---- ball (n = 3) ----------------------------------------------------------------------------------------------
template <typename S>
void BallPair(const BallParameters& p, const S* q, const S* v, const V3<S>& r, const V3<S>& rdot, const V3<S>& f,
              PairOut<S>& out) {
  const V3<S> c(q[0], q[1], q[2]);
  const V3<S> vc(v[0], v[1], v[2]);
  const V3<S> d = r - c;
  const S eps = S(p.gap_smoothing);
  const S norm = sqrt(d.squaredNorm() + eps * eps);
  out.gap = norm - eps;                           // (2.14), smoothed
  out.gap_rate = d.dot(rdot - vc) / norm;
  const S feps = S(p.force_smoothing);
  out.normal_force = sqrt(f.squaredNorm() + feps * feps) - feps;  // pulling allowed: force magnitude
  for (int i = 0; i < 3; ++i) out.generalized_force[i] = -f[i];  // J_o = I
  out.frame = d;
}

// ---- box (n = 2) -----------------------------------------------------------------------------------------------
template <typename S>
void BoxPair(const BoxParameters& p, const S* q, const S* v, const V3<S>& r, const V3<S>& rdot, const V3<S>& f,
             PairOut<S>& out) {
  const double ca = std::cos(p.push_normal_yaw), sa = std::sin(p.push_normal_yaw);
  const V3<S> n(S(ca), S(sa), S(0));
  const V3<S> t(S(-sa), S(ca), S(0));
  const double half = 0.5 * (std::abs(ca) * p.size.x() + std::abs(sa) * p.size.y());
  const V3<S> c(q[0], q[1], S(0.5 * p.size.z()));
  const V3<S> vc(v[0], v[1], S(0));
  const V3<S> d = r - c;
  out.gap = n.dot(d) - S(half);
  out.gap_rate = n.dot(rdot - vc);
  out.normal_force = n.dot(f);
  out.generalized_force[0] = -f.x();
  out.generalized_force[1] = -f.y();
  out.tangential_force[0] = t.dot(f);
  out.tangential_force[1] = f.z();
  out.frame = V3<S>(t.dot(d), n.dot(d), d.z());
}

/// Evaluates `pair` once in AD and scatters value and derivatives into `out`.
template <int n, typename PairFn>
void EvaluatePairAd(const double* q, const double* v, const ContactKinematics& contact, PairFn&& pair,
                    PairQuantities& out) {
  constexpr int nv = 2 * n + 9;
  using Ad = AdN<nv>;
  Ad qa[PairQuantities::kMaxDof], va[PairQuantities::kMaxDof];
  auto seed = [](double value, int index) { return Ad(value, nv, index); };
  for (int i = 0; i < n; ++i) {
    qa[i] = seed(q[i], i);
    va[i] = seed(v[i], n + i);
  }
  V3<Ad> r, rdot, f;
  for (int i = 0; i < 3; ++i) {
    r[i] = seed(contact.position[i], 2 * n + i);
    rdot[i] = seed(contact.velocity[i], 2 * n + 3 + i);
    f[i] = seed(contact.force[i], 2 * n + 6 + i);
  }
  PairOut<Ad> o;
  o.gap = o.gap_rate = o.normal_force = Ad(0.0);
  for (auto& g : o.generalized_force) g = Ad(0.0);
  o.tangential_force[0] = o.tangential_force[1] = Ad(0.0);
  for (int i = 0; i < 3; ++i) o.frame[i] = Ad(0.0);
  pair(qa, va, r, rdot, f, o);
  const int iq = 0, iv = n, ir = 2 * n, ird = 2 * n + 3, iff = 2 * n + 6;
  auto grad = [](const Ad& a, int start, int count) { return a.derivatives().segment(start, count).transpose(); };
  out.gap = o.gap.value();
  out.dgap_dq = grad(o.gap, iq, n);
  out.dgap_dr = grad(o.gap, ir, 3);
  out.gap_rate = o.gap_rate.value();
  out.dgaprate_dq = grad(o.gap_rate, iq, n);
  out.dgaprate_dv = grad(o.gap_rate, iv, n);
  out.dgaprate_dr = grad(o.gap_rate, ir, 3);
  out.dgaprate_drdot = grad(o.gap_rate, ird, 3);
  out.normal_force = o.normal_force.value();
  out.dlambda_dq = grad(o.normal_force, iq, n);
  out.dlambda_df = grad(o.normal_force, iff, 3);
  for (int i = 0; i < n; ++i) {
    const Ad& Q = o.generalized_force[i];
    out.generalized_force[i] = Q.value();
    out.dQ_dq.row(i) = grad(Q, iq, n);
    out.dQ_dr.row(i) = grad(Q, ir, 3);
    out.dQ_df.row(i) = grad(Q, iff, 3);
  }
  for (int i = 0; i < 2; ++i) {
    out.tangential_force[i] = o.tangential_force[i].value();
    out.dtangential_dq.row(i) = grad(o.tangential_force[i], iq, n);
    out.dtangential_df.row(i) = grad(o.tangential_force[i], iff, 3);
  }
  for (int i = 0; i < 3; ++i) {
    out.frame_coordinates[i] = o.frame[i].value();
    out.dframe_dq.row(i) = grad(o.frame[i], iq, n);
    out.dframe_dr.row(i) = grad(o.frame[i], ir, 3);
  }
}

class Door final : public ObjectModel {
 public:
  explicit Door(const DoorParameters& p) : p_(p) {}
  ObjectKind Kind() const override { return ObjectKind::kDoor; }
  int Dofs() const override { return 1; }
  bool IsGeometric() const override { return true; }
  bool HasContactFrame() const override { return true; }
  Eigen::Vector2d ContactFrameSize() const override { return {p_.width, p_.height}; }
  double FrameMargin() const override { return p_.frame_margin; }
  void EvaluateFree(const double* q, const double* v, FreeDynamics& out) const override {
    // I_h theta_dd = Q - b,  b = k (theta - theta_rest) + d theta_d.
    out.inverse_mass(0, 0) = 1.0 / p_.HingeInertia();
    out.bias[0] = p_.stiffness * (q[0] - p_.rest_angle) + p_.damping * v[0];
    out.dbias_dq(0, 0) = p_.stiffness;
    out.dbias_dv(0, 0) = p_.damping;
  }
  void EvaluatePair(const double* q, const double* v, const ContactKinematics& c, PairQuantities& out) const override {
    EvaluatePairAd<1>(q, v, c, [this](auto&&... a) { DoorPair(p_, a...); }, out);
  }
  Eigen::Vector3d ReferencePoint(const double* q) const override {
    const double a = p_.yaw - q[0];
    return p_.hinge_position + Eigen::Vector3d(std::cos(a), std::sin(a), 0) * 0.5 * p_.width +
           Eigen::Vector3d(0, 0, 0.5 * p_.height);
  }

 private:
  DoorParameters p_;
};

class Ball final : public ObjectModel {
 public:
  explicit Ball(const BallParameters& p) : p_(p) {}
  ObjectKind Kind() const override { return ObjectKind::kBall; }
  int Dofs() const override { return 3; }
  bool IsGeometric() const override { return false; }
  void EvaluateFree(const double* q, const double* v, FreeDynamics& out) const override {
    // m c_dd = Q - b, b = -m g (gravity along -z).
    out.inverse_mass.setIdentity();
    out.inverse_mass /= p_.mass;
    out.bias.setZero();
    out.bias[2] = p_.mass * 9.81;
    out.dbias_dq.setZero();
    out.dbias_dv.setZero();
    if (q[2] < p_.radius) {
      // Ground: a stiff, critically damped spring below z = radius, so a landed ball rests instead of falling
      // forever (the planner only cares about where it lands; see the landing rest cost).
      const double k = 4000.0 * p_.mass, d = 2.0 * std::sqrt(k * p_.mass);
      out.bias[2] -= k * (p_.radius - q[2]) - d * v[2];
      out.dbias_dq(2, 2) = k;
      out.dbias_dv(2, 2) = d;
      // Ground friction: a landed ball stops where it lands (it must not slide on to the target). Rate 50 / s,
      // below the explicit-Euler limit 2 / dt of the planner's 60 Hz grid.
      const double c = 50.0 * p_.mass;
      out.bias[0] += c * v[0];
      out.bias[1] += c * v[1];
      out.dbias_dv(0, 0) = c;
      out.dbias_dv(1, 1) = c;
    }
  }
  void EvaluatePair(const double* q, const double* v, const ContactKinematics& c, PairQuantities& out) const override {
    EvaluatePairAd<3>(q, v, c, [this](auto&&... a) { BallPair(p_, a...); }, out);
  }
  Eigen::Vector3d ReferencePoint(const double* q) const override { return {q[0], q[1], q[2]}; }

 private:
  BallParameters p_;
};

class Box final : public ObjectModel {
 public:
  explicit Box(const BoxParameters& p) : p_(p) {}
  ObjectKind Kind() const override { return ObjectKind::kBox; }
  int Dofs() const override { return 2; }
  bool IsGeometric() const override { return true; }
  void EvaluateFree(const double*, const double* v, FreeDynamics& out) const override {
    // m a = Q - b, b = mu m g v / sqrt(|v|^2 + eps^2): smoothed Coulomb friction on the ground.
    out.inverse_mass.setIdentity();
    out.inverse_mass /= p_.mass;
    const double eps = p_.velocity_smoothing;
    const double s2 = v[0] * v[0] + v[1] * v[1] + eps * eps;
    const double s = std::sqrt(s2);
    const double c = p_.friction * p_.mass * 9.81;
    out.bias << c * v[0] / s, c * v[1] / s;
    out.dbias_dq.setZero();
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) out.dbias_dv(i, j) = c * ((i == j ? 1.0 / s : 0.0) - v[i] * v[j] / (s2 * s));
  }
  void EvaluatePair(const double* q, const double* v, const ContactKinematics& c, PairQuantities& out) const override {
    EvaluatePairAd<2>(q, v, c, [this](auto&&... a) { BoxPair(p_, a...); }, out);
  }
  Eigen::Vector3d ReferencePoint(const double* q) const override { return {q[0], q[1], 0.5 * p_.size.z()}; }

 private:
  BoxParameters p_;
};

}  // namespace

const char* ToString(ObjectKind kind) {
  switch (kind) {
    case ObjectKind::kDoor: return "door";
    case ObjectKind::kBall: return "ball";
    case ObjectKind::kBox: return "box";
  }
  return "unknown";
}

std::unique_ptr<ObjectModel> MakeDoor(const DoorParameters& p) { return std::make_unique<Door>(p); }
std::unique_ptr<ObjectModel> MakeBall(const BallParameters& p) { return std::make_unique<Ball>(p); }
std::unique_ptr<ObjectModel> MakeBox(const BoxParameters& p) { return std::make_unique<Box>(p); }

void ResizeFor(int n, PairQuantities& q) {
  q.dgap_dq.setZero(n);
  q.dgaprate_dq.setZero(n);
  q.dgaprate_dv.setZero(n);
  q.dlambda_dq.setZero(n);
  q.generalized_force.setZero(n);
  q.dQ_dq.setZero(n, n);
  q.dQ_dr.setZero(n, 3);
  q.dQ_df.setZero(n, 3);
  q.dframe_dq.setZero(3, n);
  q.dtangential_dq.setZero(2, n);
}

void ResizeFor(int n, FreeDynamics& d) {
  d.inverse_mass.setZero(n, n);
  d.bias.setZero(n);
  d.dbias_dq.setZero(n, n);
  d.dbias_dv.setZero(n, n);
}

}  // namespace alma::planner
