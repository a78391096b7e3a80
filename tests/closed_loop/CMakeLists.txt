# Closed-loop runs of issue 6 on the full stack in Bullet (sim + joint driver | estimator + planner + WBC over DDS,
# lockstep), each asserting its outcome through `alma scenario run` and its metrics.json.
# They do not pass yet (docs/scenarios.md, "Status"), so they are registered only with -DALMA_CLOSED_LOOP_TESTS=ON:
#   cmake -S . -B build -DALMA_CLOSED_LOOP_TESTS=ON && cmake --build build && (cd build && ctest -L closed_loop)
option(ALMA_CLOSED_LOOP_TESTS "Register the closed-loop Bullet runs of issue 6 (ctest label closed_loop)" OFF)
if(ALMA_CLOSED_LOOP_TESTS AND TARGET alma_runtime_testing)
  alma_add_gtest(closed_loop_test SOURCES closed_loop_test.cpp
    LIBS alma_runtime_testing nlohmann_json::nlohmann_json LABELS closed_loop TIMEOUT 3600)
  add_dependencies(closed_loop_test alma)
endif()
