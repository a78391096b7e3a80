// Static joint torques and their analytical derivatives (see static_torques.hpp for the formulas).
#include "alma/model/static_torques.hpp"

#include "alma/model/algorithms.hpp"
#include "alma/model/model.hpp"

namespace alma::model {

using Eigen::Vector3d;

StaticTorques::StaticTorques(const Model& model, std::vector<int> joints_v, int max_forces)
    : tau(Eigen::VectorXd::Zero(static_cast<int>(joints_v.size()))),
      dtau_dq(Eigen::MatrixXd::Zero(static_cast<int>(joints_v.size()), model.nv())),
      dtau_df(Eigen::MatrixXd::Zero(static_cast<int>(joints_v.size()), 3 * max_forces)),
      model_(&model),
      data_(model),
      com_(model.num_bodies(), Vector3d::Zero()),
      gravity_(model.num_bodies(), Vector3d::Zero()) {
  nb_ = model.num_bodies();
  subtree_.assign(static_cast<size_t>(nb_) * nb_, 0);
  for (int body = 0; body < nb_; ++body)
    for (int b = body; b >= 0; b = model.bodies()[b].parent) subtree_[static_cast<size_t>(b) * nb_ + body] = 1;
  for (int v : joints_v) {
    int body = -1;
    for (int b = 1; b < model.num_bodies(); ++b)
      if (model.bodies()[b].idx_v == v) body = b;
    if (body < 0 || model.bodies()[body].type != JointType::kRevolute)
      throw ModelError(model.source() + ": StaticTorques: velocity index " + std::to_string(v) +
                       " is not a revolute joint");
    joint_body_.push_back(body);
  }
}

void StaticTorques::Compute(const Eigen::VectorXd& q, const int* frames, const Eigen::Matrix3Xd& forces) {
  const Model& m = *model_;
  const auto& bodies = m.bodies();
  const int nb = m.num_bodies(), nc = static_cast<int>(forces.cols());
  ForwardKinematics(m, data_, q);
  for (int b = 0; b < nb; ++b) {
    com_[b] = data_.body_position[b] + data_.body_rotation[b] * bodies[b].com;
    gravity_[b] = bodies[b].mass * m.gravity();
  }
  auto axis = [&](int b) -> Vector3d { return data_.body_rotation[b] * bodies[b].axis; };
  // A(w) = sum over the point forces on D(root) of (w x (x - p)) x F: the change of the moment about p when every
  // lever turns with w.
  auto turned_moment = [&](int root, const Vector3d& p, const Vector3d& w) {
    Vector3d a = Vector3d::Zero();
    for (int b = 0; b < nb; ++b)
      if (InSubtree(b, root)) a += w.cross(com_[b] - p).cross(gravity_[b]);
    for (int c = 0; c < nc; ++c)
      if (InSubtree(m.frames()[frames[c]].body, root))
        a += w.cross(data_.frame_position[frames[c]] - p).cross(forces.col(c));
    return a;
  };
  dtau_dq.setZero();
  dtau_df.setZero();
  for (int s = 0; s < static_cast<int>(joint_body_.size()); ++s) {
    const int bi = joint_body_[s];
    const Vector3d z = axis(bi), p = data_.body_position[bi];
    Vector3d moment = Vector3d::Zero();
    for (int b = 0; b < nb; ++b)
      if (InSubtree(b, bi)) moment += (com_[b] - p).cross(gravity_[b]);
    for (int c = 0; c < nc; ++c) {
      if (!InSubtree(m.frames()[frames[c]].body, bi)) continue;
      const Vector3d d = data_.frame_position[frames[c]] - p;
      moment += d.cross(forces.col(c));
      dtau_df.block<1, 3>(s, 3 * c) = -z.cross(d).transpose();  // -z . (d x f) = -(z x d) . f
    }
    tau[s] = -z.dot(moment);
    // Base orientation (tangent: a world-frame rotation of the whole robot): every lever and z turn.
    if (m.floating_base()) {
      for (int a = 0; a < 3; ++a) {
        const Vector3d w = Vector3d::Unit(a);
        dtau_dq(s, 3 + a) = -w.cross(z).dot(moment) - z.dot(turned_moment(bi, p, w));
      }
    }
    for (int bj = 1; bj < nb; ++bj) {
      const Body& j = bodies[bj];
      if (j.idx_v < 0) continue;
      const Vector3d zj = axis(bj);
      if (InSubtree(bi, bj)) {  // j is i or proximal to it: D(i) and z_i turn about z_j (a prismatic j moves them)
        if (j.type == JointType::kRevolute) dtau_dq(s, j.idx_v) = -zj.cross(z).dot(moment) - z.dot(turned_moment(bi, p, zj));
      } else if (InSubtree(bj, bi)) {  // j inside D(i): only D(j) moves
        if (j.type == JointType::kRevolute) {
          dtau_dq(s, j.idx_v) = -z.dot(turned_moment(bj, data_.body_position[bj], zj));
        } else {  // translation along z_j: the moment of every force on D(j) changes by z_j x F
          Vector3d a = Vector3d::Zero();
          for (int b = 0; b < nb; ++b)
            if (InSubtree(b, bj)) a += zj.cross(gravity_[b]);
          for (int c = 0; c < nc; ++c)
            if (InSubtree(m.frames()[frames[c]].body, bj)) a += zj.cross(forces.col(c));
          dtau_dq(s, j.idx_v) = -z.dot(a);
        }
      }
    }
  }
}

}  // namespace alma::model
