# Whole-body controller (thesis sec. 2.4, refs [20, 21]): QP solver, hierarchical QP, WBC formulation.
alma_add_library(alma_qp
  SOURCES src/qp_solver.cpp src/hierarchical_qp.cpp src/qp_problems.cpp
  PUBLIC_LIBS Eigen3::Eigen)

# WBC formulation on the model library (no DDS).
if(TARGET alma_model)
  alma_add_library(alma_wbc SOURCES src/whole_body_controller.cpp PUBLIC_LIBS alma_qp alma_model)
  # `alma bench wbc` (compiled into the alma CLI).
  alma_add_library(alma_wbc_cli_paths SOURCES cli/wbc_paths.cpp PRIVATE_LIBS alma_paths NO_INSTALL)
  target_include_directories(alma_wbc_cli_paths PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cli)
  alma_add_cli_sources(SOURCES cli/bench_wbc.cpp LIBS alma_wbc alma_wbc_cli_paths alma_estimator nlohmann_json::nlohmann_json)
endif()

alma_add_cli_sources(SOURCES cli/bench_qp.cpp LIBS alma_qp nlohmann_json::nlohmann_json)


if(ALMA_BUILD_TESTS)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(ALMA_IPOPT REQUIRED IMPORTED_TARGET ipopt)
  add_library(alma_wbc_test_support STATIC test/ipopt_qp.cpp)
  target_include_directories(alma_wbc_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/test)
  target_link_libraries(alma_wbc_test_support PUBLIC alma_qp Eigen3::Eigen PRIVATE PkgConfig::ALMA_IPOPT)
  alma_add_gtest(test_qp_solver SOURCES test/test_qp_solver.cpp
                 LIBS alma_qp alma_wbc_test_support alma_test_allocation LABELS wbc)
  alma_add_gtest(test_hierarchical_qp SOURCES test/test_hierarchical_qp.cpp
                 LIBS alma_qp alma_wbc_test_support alma_test_allocation LABELS wbc)
  if(TARGET alma_wbc)
    alma_add_gtest(test_whole_body_controller SOURCES test/test_whole_body_controller.cpp
                   LIBS alma_wbc alma_wbc_test_support alma_test_allocation LABELS wbc)
  endif()
endif()

# MpcPlan -> WbcReference adapter (DDS-free; uses the planner's header-only layout and Euler helpers) and the
# WBC DDS component (type `wbc`, registered in the alma CLI).
if(TARGET alma_wbc)
  alma_add_library(alma_wbc_plan_adapter SOURCES src/plan_adapter.cpp src/release_timing.cpp PUBLIC_LIBS alma_wbc)
  target_include_directories(alma_wbc_plan_adapter PRIVATE ${PROJECT_SOURCE_DIR}/components/planner/include)
  if(TARGET alma_runtime)
    alma_add_library(alma_wbc_component SOURCES src/wbc_component.cpp PUBLIC_LIBS alma_wbc_plan_adapter alma_runtime
      PRIVATE_LIBS alma_paths)
    alma_add_cli_sources(SOURCES cli/register_wbc.cpp LIBS alma_wbc_component)
  endif()
  if(ALMA_BUILD_TESTS AND TARGET alma_wbc_component)
    alma_add_gtest(test_plan_adapter SOURCES test/test_plan_adapter.cpp
                   LIBS alma_wbc_component alma_test_allocation LABELS wbc)
    target_include_directories(test_plan_adapter PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/test)
    target_include_directories(test_plan_adapter PRIVATE ${PROJECT_SOURCE_DIR}/components/planner/include)
    alma_add_gtest(test_release_timing SOURCES test/test_release_timing.cpp
                   LIBS alma_wbc_component alma_test_allocation LABELS wbc)
    target_include_directories(test_release_timing PRIVATE ${PROJECT_SOURCE_DIR}/components/planner/include)
    alma_add_gtest(test_wbc_component SOURCES test/test_wbc_component.cpp
                   LIBS alma_wbc_component alma_runtime_testing alma_test_allocation LABELS wbc TIMEOUT 600)
    target_include_directories(test_wbc_component PRIVATE ${PROJECT_SOURCE_DIR}/components/planner/include
                               ${CMAKE_CURRENT_SOURCE_DIR}/test)
    if(TARGET alma_planner_component)  # the real planner feeding the WBC
      target_link_libraries(test_wbc_component PRIVATE alma_planner_component)
      target_compile_definitions(test_wbc_component PRIVATE ALMA_WBC_TEST_WITH_PLANNER)
    endif()
  endif()
endif()
