# Joint driver (thesis (2.19)): the joint law, limits and modes as pure code (alma_joint_driver), and the
# component with its backends (alma_joint_driver_component; `backend: sim`, and `backend: can` on hw/can).
alma_add_library(alma_joint_driver
  SOURCES src/joint_law.cpp src/limits.cpp
  PUBLIC_LIBS Eigen3::Eigen
  PRIVATE_LIBS urdfdom::urdfdom_model)

alma_add_gtest(test_joint_law
  SOURCES test/test_joint_law.cpp
  LIBS alma_joint_driver)

if(TARGET alma_runtime)
  alma_add_library(alma_joint_driver_component
    SOURCES src/joint_driver_component.cpp src/sim_backend.cpp src/can_backend.cpp src/joint_inertia.cpp
    PUBLIC_LIBS alma_joint_driver alma_runtime alma_can
    PRIVATE_LIBS alma_model)
  alma_add_cli_sources(SOURCES src/register_joint_driver.cpp LIBS alma_joint_driver_component)
  alma_add_gtest(test_joint_driver_component
    SOURCES test/test_joint_driver_component.cpp
    LIBS alma_joint_driver_component alma_runtime_testing
    TIMEOUT 600)
  # backend: can against the actuator emulator (hw/emulator) over the user-space bus: fault injection, watchdog,
  # rejected commands, allocation-free cycle.
  alma_add_gtest(test_can_driver
    SOURCES test/can_driver_test.cpp
    LIBS alma_joint_driver_component alma_can_emulator alma_runtime_testing alma_test_allocation
    LABELS can
    TIMEOUT 300)
endif()
if(TARGET alma_joint_driver_component)
  alma_add_gtest(test_joint_inertia
    SOURCES test/test_joint_inertia.cpp
    LIBS alma_joint_driver_component)
endif()
