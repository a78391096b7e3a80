# Test support shared by the components' tests (linked by name from their CMakeLists.txt).
add_library(alma_test_allocation OBJECT allocation_counter.cpp)
target_include_directories(alma_test_allocation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Replay driver linked into every fuzz target in builds without libFuzzer (alma_add_fuzzer).
add_library(alma_fuzz_replay OBJECT fuzz_replay_main.cpp)
