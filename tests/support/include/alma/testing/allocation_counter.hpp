#pragma once
// Test support shared by every component's tests: counts the heap allocations of this process in a window.
// Link the object library `alma_test_allocation` into the test executable (it replaces the global operator
// new/delete and interposes malloc/calloc/realloc/posix_memalign/aligned_alloc, so Eigen's aligned allocations
// and allocations on other threads are counted too).
#include <cstddef>

namespace alma::testing {
/// Starts counting from zero.
void StartCountingAllocations();
/// Stops counting and returns the number of allocations since StartCountingAllocations().
std::size_t StopCountingAllocations();
}  // namespace alma::testing
