# Model tests. test_model_engines cross-checks against Bullet (sim/bullet_robot, another component's library)
# and DART (libdart-dev, test-only).
alma_add_gtest(test_model_loading SOURCES test_model_loading.cpp LIBS alma_model)
alma_add_gtest(test_model_dynamics SOURCES test_model_dynamics.cpp LIBS alma_model)
alma_add_gtest(test_model_allocation SOURCES test_model_allocation.cpp LIBS alma_model)

# Cross-checks against independent engines: Bullet (the simulator's library) and DART (test-only dependency).
find_package(DART 6 CONFIG QUIET COMPONENTS dart)
if(ALMA_MODEL_HAVE_BULLET_CHECK AND DART_FOUND)
  alma_add_gtest(test_model_engines SOURCES test_model_engines.cpp
    LIBS alma_model alma_model_bullet_check alma_sim_bullet_robot urdfdom::urdfdom_model dart)
  target_include_directories(test_model_engines PRIVATE ${urdfdom_INCLUDE_DIRS})
else()
  message(STATUS "alma_model: test_model_engines needs sim/bullet_robot and DART (libdart-dev); not built")
endif()

# The CLI as a user runs it (the `alma` target is defined later, in components/cli).
if(ALMA_MODEL_HAVE_BULLET_CHECK)
  add_test(NAME test_model_cli
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:alma> ${PROJECT_SOURCE_DIR}
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(test_model_cli PROPERTIES TIMEOUT 600)
endif()
