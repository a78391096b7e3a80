#pragma once
// The forward-mode AD scalar the model algorithms are instantiated for: dynamic size with a fixed capacity of
// 64 directions, so no heap allocation.
#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

namespace alma::model {
using AdDerivative = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 64, 1>;
using AdScalar = Eigen::AutoDiffScalar<AdDerivative>;
}  // namespace alma::model
