alma_add_gtest(recorder_mcap_test SOURCES mcap_test.cpp LIBS alma_recorder LABELS recorder TIMEOUT 120)
# The take path's byte arena (private raw_type.hpp): exact appends, no allocation once warm.
alma_add_gtest(recorder_arena_test SOURCES arena_test.cpp LIBS alma_test_allocation fastrtps fastcdr LABELS recorder TIMEOUT 60)
target_include_directories(recorder_arena_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../dds/src)
alma_add_fuzzer(fuzz_mcap_reader SOURCES fuzz_mcap_reader.cpp LIBS alma_recorder
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_corpus SECONDS 30)

# DDS tests run the `alma` executable (record, recover, info, play, export, plot).
alma_add_gtest(recorder_dds_test SOURCES recorder_dds_test.cpp
  LIBS alma_recorder_dds alma_runtime_testing nlohmann_json::nlohmann_json LABELS recorder TIMEOUT 300)
add_dependencies(recorder_dds_test alma)

add_executable(recorder_synthetic_stack synthetic_stack_main.cpp)
target_link_libraries(recorder_synthetic_stack PRIVATE alma_runtime)
alma_warnings(recorder_synthetic_stack)
set_target_properties(recorder_synthetic_stack PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)

# Component replay: the estimator's recorded inputs played into a fresh estimator (issue 7, item 4).
if(TARGET alma_estimator_component)
  alma_add_gtest(recorder_component_replay_test SOURCES component_replay_test.cpp
    LIBS alma_recorder_dds alma_estimator_component alma_runtime_testing nlohmann_json::nlohmann_json
    LABELS recorder TIMEOUT 300)
endif()
