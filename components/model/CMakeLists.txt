# Model library: URDF -> kinematic tree, kinematics, CMM, CRBA, RNEA and the planner's derivatives.
alma_add_library(alma_model
  SOURCES
    src/model.cpp
    src/algorithms_double.cpp
    src/algorithms_ad.cpp
    src/centroidal_kinematics.cpp
    src/derivatives.cpp
    src/static_torques.cpp
  PUBLIC_LIBS Eigen3::Eigen
  PRIVATE_LIBS urdfdom::urdfdom_model ${console_bridge_LIBRARIES})
target_include_directories(alma_model PRIVATE ${urdfdom_INCLUDE_DIRS})

# Cross-check against Bullet (needs the simulator's alma_sim_bullet_robot, defined later in sim/).
set(ALMA_MODEL_HAVE_BULLET_CHECK OFF)
if(EXISTS ${PROJECT_SOURCE_DIR}/sim/bullet_robot/CMakeLists.txt)
  set(ALMA_MODEL_HAVE_BULLET_CHECK ON)
  alma_add_library(alma_model_bullet_check
    SOURCES cli/bullet_check.cpp
    PUBLIC_LIBS alma_model
    PRIVATE_LIBS alma_sim_bullet_robot alma_paths
    NO_INSTALL)
  target_include_directories(alma_model_bullet_check PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cli)
endif()

# `alma model info|check`, `alma bench model`.
if(ALMA_MODEL_HAVE_BULLET_CHECK)
  alma_add_cli_sources(SOURCES cli/model_cli.cpp cli/bench_model.cpp
    LIBS alma_model alma_model_bullet_check nlohmann_json::nlohmann_json)
endif()

if(ALMA_BUILD_TESTS)
  add_subdirectory(test)
endif()
