// Explicit instantiation of the model algorithms for double, and the double-only helpers.
#include <cmath>

#include "algorithms_impl.hpp"

namespace alma::model {

Eigen::VectorXd RandomConfiguration(const Model& model, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::VectorXd q(model.nq());
  int offset = 0;
  if (model.floating_base()) {
    for (int k = 0; k < 3; ++k) q[k] = unit(rng);
    Eigen::Vector4d quat(normal(rng), normal(rng), normal(rng), normal(rng));
    q.segment<4>(3) = quat.normalized();
    offset = 7;
  }
  for (int j = 0; j < model.nj(); ++j) {
    double lo = model.lower_position_limit()[j], hi = model.upper_position_limit()[j];
    if (!std::isfinite(lo) || !std::isfinite(hi)) {
      lo = -M_PI;
      hi = M_PI;
    }
    q[offset + j] = lo + (hi - lo) * 0.5 * (unit(rng) + 1.0);
  }
  return q;
}

}  // namespace alma::model

ALMA_MODEL_INSTANTIATE(double)
