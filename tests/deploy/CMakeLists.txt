# Deployment tests (issue 10): install into a temporary prefix and run from the installed tree only.
# Needs every installed target built (ctest after a full build, as CI does).
add_test(NAME deploy_install_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(deploy_install_test PROPERTIES TIMEOUT 900 LABELS deploy)

# Real-time execution: one SCHED_FIFO thread for several components, launch-file syntax.
if(TARGET alma_runtime_testing)
  alma_add_gtest(deploy_realtime_test SOURCES realtime_test.cpp LIBS alma_runtime_testing LABELS deploy TIMEOUT 120)
  add_dependencies(deploy_realtime_test alma)
endif()

# Systemd readiness check (alma component wait-active) and clean stop on SIGTERM.
add_test(NAME deploy_readiness_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readiness_test.sh $<TARGET_FILE:alma> ${PROJECT_SOURCE_DIR})
set_tests_properties(deploy_readiness_test PROPERTIES TIMEOUT 300 LABELS deploy)

# Multi-host option: Fast DDS Discovery Server on loopback.
if(TARGET alma_runtime_testing)
  alma_add_gtest(deploy_discovery_server_test SOURCES discovery_server_test.cpp LIBS alma_runtime_testing
    LABELS deploy TIMEOUT 120)
endif()
