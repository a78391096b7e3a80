# alma_sim_world: the Bullet world (robot, ground, doors/balls/boxes, sensors, fixed step). No DDS.
alma_add_library(alma_sim_world
  SOURCES src/world.cpp src/world_config.cpp
  PUBLIC_LIBS alma_sim_bullet_robot
  PRIVATE_LIBS yaml-cpp)

alma_add_gtest(test_sim_world
  SOURCES test/test_world.cpp
  LIBS alma_sim_world)

# DDS side (sim component, lockstep) and CLI: only when the runtime exists.
if(TARGET alma_runtime AND TARGET alma_msgs)
  include(${CMAKE_CURRENT_SOURCE_DIR}/dds.cmake OPTIONAL)
endif()
