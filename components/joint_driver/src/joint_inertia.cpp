#include "alma/joint_driver/joint_inertia.hpp"

#include "alma/model/algorithms.hpp"
#include "alma/model/model.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace alma::joint_driver {

Eigen::VectorXd JointInertiasFromUrdf(const std::string& urdf_path, const std::vector<std::string>& joint_names) {
  const model::Model m = model::Model::FromUrdfFile(urdf_path, model::ModelOptions::AlmaC());
  model::Data<double> data(m);
  const int nj = m.nj(), nb = m.nv() - nj;
  Eigen::VectorXd per_model = Eigen::VectorXd::Constant(nj, std::numeric_limits<double>::infinity());
  for (const double angle : {0.0, 0.8, -0.8}) {
    Eigen::VectorXd q = m.Neutral();
    q.tail(nj).setConstant(angle);
    const Eigen::MatrixXd Mj = model::Crba(m, data, q).bottomRightCorner(nj, nj);
    const Eigen::MatrixXd Mj_inv = Mj.inverse();
    for (int i = 0; i < nj; ++i) per_model[i] = std::min(per_model[i], 1.0 / Mj_inv(i, i));
  }
  (void)nb;
  Eigen::VectorXd out(static_cast<Eigen::Index>(joint_names.size()));
  for (size_t k = 0; k < joint_names.size(); ++k) {
    const auto it = std::find(m.joint_names().begin(), m.joint_names().end(), joint_names[k]);
    if (it == m.joint_names().end())
      throw std::runtime_error("joint driver: URDF '" + urdf_path + "' has no joint '" + joint_names[k] + "'");
    out[static_cast<Eigen::Index>(k)] = per_model[it - m.joint_names().begin()];
  }
  return out;
}

}  // namespace alma::joint_driver
