# Planner: the contact-implicit OCP (2.1) on the model library, the MPC loop, scenarios, `alma plan`.
alma_add_library(alma_planner
  SOURCES
    src/object_models.cpp
    src/gait.cpp
    src/contact_implicit_problem.cpp
    src/scenario.cpp
    src/mpc.cpp
    src/plan_runner.cpp
  PUBLIC_LIBS alma_model alma_ocp_solver Eigen3::Eigen
  PRIVATE_LIBS alma_paths yaml-cpp nlohmann_json::nlohmann_json)
# Config and the installed plot script are found through alma::paths::DataDir() (source or installed tree).
target_compile_definitions(alma_planner PRIVATE
  ALMA_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/scripts/plot_plan.py")
install(PROGRAMS scripts/plot_plan.py DESTINATION share/alma/scripts)

alma_add_cli_sources(SOURCES cli/plan_commands.cpp LIBS alma_planner nlohmann_json::nlohmann_json)

if(ALMA_BUILD_TESTS)
  alma_add_gtest(planner_objects_test SOURCES test/object_models_test.cpp LIBS alma_planner LABELS planner)
  alma_add_gtest(planner_problem_test SOURCES test/problem_test.cpp LIBS alma_planner LABELS planner)
  alma_add_gtest(planner_scenario_test SOURCES test/scenario_test.cpp LIBS alma_planner LABELS planner)
endif()
if(ALMA_BUILD_TESTS)
  alma_add_gtest(planner_allocation_test SOURCES test/allocation_test.cpp LIBS alma_planner alma_test_allocation LABELS planner)
  alma_add_gtest(planner_closed_loop_test SOURCES test/closed_loop_test.cpp LIBS alma_planner LABELS planner TIMEOUT 1200)
endif()

# The DDS component (only this part links the runtime; the algorithm library above stays DDS-free).
if(TARGET alma_runtime)
  alma_add_library(alma_planner_component
    SOURCES src/planner_component.cpp
    PUBLIC_LIBS alma_planner alma_runtime)
  alma_add_cli_sources(SOURCES cli/register_planner.cpp LIBS alma_planner_component)
  if(ALMA_BUILD_TESTS AND TARGET alma_runtime_testing)
    alma_add_gtest(planner_component_test SOURCES test/planner_component_test.cpp
      LIBS alma_planner_component alma_runtime_testing LABELS planner TIMEOUT 300)
  endif()
endif()
