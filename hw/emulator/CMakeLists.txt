# Actuator emulator: answers on the CAN buses as the ALMA C actuators would (standalone, or with the Bullet sim in
# the loop through the component `can_emulator`).
alma_add_library(alma_can_emulator
  SOURCES src/emulator.cpp
  PUBLIC_LIBS alma_can
  PRIVATE_LIBS alma_joint_driver)

alma_add_gtest(test_can_actuator
  SOURCES test/test_actuator.cpp
  LIBS alma_can_emulator
  LABELS can)

if(TARGET alma_runtime)
  alma_add_library(alma_can_emulator_component
    SOURCES src/emulator_component.cpp
    PUBLIC_LIBS alma_can_emulator alma_runtime
    PRIVATE_LIBS alma_joint_driver alma_joint_driver_component)
  alma_add_cli_sources(SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/cli/register_can_emulator.cpp LIBS alma_can_emulator_component)
endif()

# Sim + emulator + CAN joint driver in lockstep: the robot stands under a fixed PD command.
if(TARGET alma_can_emulator_component AND TARGET alma_sim_component AND TARGET alma_joint_driver_component)
  alma_add_gtest(test_can_hil
    SOURCES test/test_can_hil.cpp
    LIBS alma_can_emulator_component alma_sim_component alma_joint_driver_component alma_runtime_testing
    LABELS can
    TIMEOUT 600)
endif()

# `alma bench can`.
if(TARGET alma_joint_driver_component)
  alma_add_cli_sources(SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/cli/bench_can.cpp
                       LIBS alma_can_emulator alma_joint_driver_component nlohmann_json::nlohmann_json)
endif()
