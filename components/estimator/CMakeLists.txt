# State estimator (issue 6): linear Kalman filter of the base (IMU + leg kinematics), open-loop object estimates
# from the planner's object models, and the DDS component `estimator`.
alma_add_library(alma_estimator
  SOURCES src/kalman_filter.cpp src/state_estimator.cpp src/object_estimator.cpp src/multi_object_estimator.cpp
  PUBLIC_LIBS alma_model alma_planner Eigen3::Eigen)

if(ALMA_BUILD_TESTS)
  alma_add_gtest(estimator_filter_test SOURCES test/kalman_filter_test.cpp
    LIBS alma_estimator alma_test_allocation LABELS estimator)
  alma_add_gtest(estimator_object_test SOURCES test/object_estimator_test.cpp
    LIBS alma_estimator alma_test_allocation LABELS estimator)
  alma_add_gtest(estimator_multi_object_test SOURCES test/multi_object_estimator_test.cpp
    LIBS alma_estimator alma_test_allocation LABELS estimator)
endif()

# The DDS component (only this part links the runtime; the library above stays DDS-free).
if(TARGET alma_runtime)
  alma_add_library(alma_estimator_component
    SOURCES src/estimator_component.cpp
    PUBLIC_LIBS alma_estimator alma_runtime
    PRIVATE_LIBS alma_paths yaml-cpp)
  alma_add_cli_sources(SOURCES cli/register_estimator.cpp cli/bench_estimator.cpp
    LIBS alma_estimator_component nlohmann_json::nlohmann_json)
  if(ALMA_BUILD_TESTS AND TARGET alma_runtime_testing)
    alma_add_gtest(estimator_component_test SOURCES test/estimator_component_test.cpp
      LIBS alma_estimator_component alma_runtime_testing LABELS estimator TIMEOUT 300)
  endif()
endif()

# Closed-loop check against the simulator's truth (docs/estimator.md, "Against the simulator").
if(TARGET alma_runtime)
  add_executable(estimator_sim_compare app/estimator_sim_compare.cpp)
  target_link_libraries(estimator_sim_compare PRIVATE alma_runtime)
  alma_warnings(estimator_sim_compare)
  install(TARGETS estimator_sim_compare RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
