# Kill tests of issue 10 item 6 (docs/deploy.md, "Fault handling"): the stand_still stack in lockstep with one
# process per component group; a component is SIGKILLed mid-run and restarted. One executable, one ctest per
# component (fault_kill_planner, fault_kill_wbc, fault_kill_estimator), each well under 60 s of wall clock.
if(ALMA_BUILD_TESTS AND TARGET alma_runtime_testing AND TARGET alma_scenario_stack AND TARGET alma_sim_component
   AND TARGET alma_wbc_component AND TARGET alma_joint_driver_component)
  add_executable(fault_kill_test kill_test.cpp kill_rig.cpp)
  target_link_libraries(fault_kill_test PRIVATE alma_runtime_testing alma_scenario_stack alma_sim_component
                        alma_wbc_component alma_joint_driver_component GTest::gtest GTest::gtest_main)
  target_compile_definitions(fault_kill_test PRIVATE
    ALMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ALMA_BINARY_DIR="${PROJECT_BINARY_DIR}")
  alma_warnings(fault_kill_test)
  set_target_properties(fault_kill_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  add_dependencies(fault_kill_test alma)
  foreach(case Planner Wbc Estimator)
    string(TOLOWER ${case} lower)
    add_test(NAME fault_kill_${lower} COMMAND fault_kill_test --gtest_filter=Kill.${case}
             WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
    # RUN_SERIAL: four processes each; on an overloaded machine lost samples wait for their repair (heartbeat)
    set_tests_properties(fault_kill_${lower} PROPERTIES TIMEOUT 180 LABELS faults RUN_SERIAL TRUE)
  endforeach()
endif()
