# alma_sim_world: the Bullet world (robot, ground, doors/balls/boxes, sensors, fixed step). No DDS.
alma_add_library(alma_sim_world
  SOURCES src/world.cpp src/world_config.cpp
  PUBLIC_LIBS alma_sim_bullet_robot
  PRIVATE_LIBS alma_paths yaml-cpp)

alma_add_gtest(test_sim_world
  SOURCES test/test_world.cpp
  LIBS alma_sim_world)

# `alma bench sim` needs no DDS.
alma_add_cli_sources(SOURCES ${PROJECT_SOURCE_DIR}/sim/cli/bench_sim.cpp LIBS alma_sim_world alma_joint_driver
                     nlohmann_json::nlohmann_json)

# DDS side: the sim component (SimClock, truth topics, sensors for the joint driver's sim backend, lockstep).
if(TARGET alma_runtime AND TARGET alma_joint_driver_component)
  alma_add_library(alma_sim_component
    SOURCES src/sim_component.cpp
    PUBLIC_LIBS alma_sim_world alma_runtime)
  alma_add_gtest(test_sim_lockstep
    SOURCES test/test_lockstep.cpp
    LIBS alma_sim_component alma_joint_driver_component alma_runtime_testing
    TIMEOUT 900)
  alma_add_cli_sources(SOURCES ${PROJECT_SOURCE_DIR}/sim/cli/sim_command.cpp
                       LIBS alma_sim_component alma_joint_driver_component)
endif()
