#pragma once
// Counts heap allocations (global operator new) while a scope is active (test only).
#include <cstddef>

namespace alma::estimator::testing {
void StartCountingAllocations();
std::size_t StopCountingAllocations();  ///< allocations since StartCountingAllocations()
}  // namespace alma::estimator::testing
