# Scenarios on the full stack (docs/scenarios.md): world and launch generation (no DDS), the runner and
# `alma scenario run|list|check`.
alma_add_library(alma_scenario_stack
  SOURCES src/stack.cpp src/suite.cpp
  PUBLIC_LIBS alma_planner alma_model yaml-cpp nlohmann_json::nlohmann_json)

if(TARGET alma_runtime AND TARGET alma_recorder_dds)
  alma_add_library(alma_scenario
    SOURCES src/scenario_runner.cpp
    PUBLIC_LIBS alma_scenario_stack alma_runtime alma_recorder_dds nlohmann_json::nlohmann_json)
  target_compile_definitions(alma_scenario PRIVATE
    ALMA_SCENARIO_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/scripts/plot_scenario.py")
  install(PROGRAMS scripts/plot_scenario.py DESTINATION share/alma/scripts)
  alma_add_cli_sources(SOURCES cli/scenario_commands.cpp LIBS alma_scenario)
endif()

if(ALMA_BUILD_TESTS)
  alma_add_gtest(scenario_stack_test SOURCES test/stack_test.cpp LIBS alma_scenario_stack LABELS scenario)
endif()
