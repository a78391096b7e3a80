#pragma once
// Test support: counts heap allocations of this process (global operator new and the C allocator, which
// Eigen uses). Link alloc_counter.cpp into the test executable.
#include <cstddef>

namespace alma::wbc::test {
/// Starts counting from zero.
void StartCountingAllocations();
/// Stops counting and returns the number of allocations since StartCountingAllocations().
std::size_t StopCountingAllocations();
}  // namespace alma::wbc::test
