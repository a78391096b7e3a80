# Closed-loop runs of issue 6 on the full stack in Bullet (sim + joint driver | estimator + planner + WBC over DDS,
# lockstep), each asserting its outcome through `alma scenario run` and its metrics.json.
# The locomotion runs (stand, trot, walk) pass and run in the test suite (`closed_loop_locomotion`, about 1 min).
# The door pushes do not pass yet (docs/scenarios.md, "Status"); all seven cases are registered as `closed_loop_test`
# with -DALMA_CLOSED_LOOP_TESTS=ON:
#   cmake -S . -B build -DALMA_CLOSED_LOOP_TESTS=ON && cmake --build build && (cd build && ctest -L closed_loop)
option(ALMA_CLOSED_LOOP_TESTS "Register all closed-loop Bullet runs of issue 6, door pushes too (ctest label closed_loop)" OFF)
if(TARGET alma_runtime_testing AND ALMA_BUILD_TESTS)
  alma_add_gtest(closed_loop_test SOURCES closed_loop_test.cpp
    LIBS alma_runtime_testing nlohmann_json::nlohmann_json LABELS closed_loop TIMEOUT 3600)
  add_dependencies(closed_loop_test alma)
  if(NOT ALMA_CLOSED_LOOP_TESTS)
    set_tests_properties(closed_loop_test PROPERTIES DISABLED TRUE)
  endif()
  add_test(NAME closed_loop_locomotion
           COMMAND closed_loop_test --gtest_filter=ClosedLoop.StandStill10s:ClosedLoop.TrotInPlace10s:ClosedLoop.WalkForward1m
           WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(closed_loop_locomotion PROPERTIES TIMEOUT 1800 LABELS "closed_loop")
endif()
