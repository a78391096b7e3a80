# Test support shared by the components' tests (linked by name from their CMakeLists.txt).
add_library(alma_test_allocation OBJECT allocation_counter.cpp)
target_include_directories(alma_test_allocation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
