# Closed-loop runs of issue 6 on the full stack in Bullet (sim + joint driver | estimator + planner + WBC over DDS,
# lockstep), each asserting its outcome through `alma scenario run` and its metrics.json. A composed lockstep run
# is deterministic (docs/runtime.md), so each case is one run:
#   closed_loop_locomotion  stand still 10 s, trot in place 10 s, walk forward 1 m   (about 30 s)
#   closed_loop_door        door push, arm end-effector, stiffness 0 and 5 to 0.5 and 1.5 rad, with the joint
#                           driver on the sim backend and on CAN through the actuator emulator (about 90 s)
if(TARGET alma_runtime_testing AND ALMA_BUILD_TESTS)
  alma_add_gtest(closed_loop_test SOURCES closed_loop_test.cpp
    LIBS alma_runtime_testing nlohmann_json::nlohmann_json LABELS closed_loop TIMEOUT 3600)
  add_dependencies(closed_loop_test alma)
  # The binary's own test (every case) is the two below together.
  set_tests_properties(closed_loop_test PROPERTIES DISABLED TRUE)
  add_test(NAME closed_loop_locomotion
           COMMAND closed_loop_test --gtest_filter=ClosedLoop.StandStill10s:ClosedLoop.TrotInPlace10s:ClosedLoop.WalkForward1m
           WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(closed_loop_locomotion PROPERTIES TIMEOUT 1800 LABELS "closed_loop")
  add_test(NAME closed_loop_door
           COMMAND closed_loop_test --gtest_filter=ClosedLoop.DoorPush*
           WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(closed_loop_door PROPERTIES TIMEOUT 1800 LABELS "closed_loop")
endif()

# Issue 9: the chapter-3 suite (config/suites/chapter3.yaml). The fast subset runs in the default test command;
# the whole suite, which also rewrites the README's results table, is `cmake --build build --target scenario_suite`.
if(TARGET alma_runtime_testing AND ALMA_BUILD_TESTS)  # (the alma CLI target is defined after tests/)
  add_test(NAME scenario_suite_fast
           COMMAND alma scenario suite --fast --out ${PROJECT_BINARY_DIR}/suite_fast
           WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(scenario_suite_fast PROPERTIES TIMEOUT 1800 LABELS "closed_loop;suite")
  add_custom_target(scenario_suite
    COMMAND alma scenario suite --out ${PROJECT_BINARY_DIR}/suite --readme ${PROJECT_SOURCE_DIR}/README.md
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR} USES_TERMINAL
    COMMENT "Running the chapter-3 scenario suite on the full stack (about 10 minutes)")
endif()
