// Explicit instantiation of the model algorithms for the forward-mode AD scalar.
#include "alma/model/autodiff.hpp"
#include "algorithms_impl.hpp"

namespace alma::model {
using AdS = AdScalar;
}
ALMA_MODEL_INSTANTIATE(alma::model::AdScalar)
