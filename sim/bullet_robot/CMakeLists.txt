# alma_sim_bullet_robot: URDF (urdfdom) -> Bullet Featherstone btMultiBody in double precision, with the
# generalized-coordinate conventions of docs/notation.md. No DDS.

# Bullet (double precision) as one interface target for every sim library.
if(NOT TARGET alma_bullet)
  add_library(alma_bullet INTERFACE)
  target_include_directories(alma_bullet SYSTEM INTERFACE ${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR})
  target_compile_definitions(alma_bullet INTERFACE BT_USE_DOUBLE_PRECISION)
  foreach(lib BulletDynamics-float64 BulletCollision-float64 LinearMath-float64)
    find_library(ALMA_BULLET_${lib} NAMES ${lib} PATHS ${BULLET_ROOT_DIR}/${BULLET_LIBRARY_DIRS} REQUIRED)
    target_link_libraries(alma_bullet INTERFACE ${ALMA_BULLET_${lib}})
  endforeach()
  alma_install_library(alma_bullet)  # exported (system paths) because alma::sim_bullet_robot links it
endif()

alma_add_library(alma_sim_bullet_robot
  SOURCES src/bullet_robot.cpp src/precision_check.cpp
  PUBLIC_LIBS alma_bullet Eigen3::Eigen
  PRIVATE_LIBS urdfdom::urdfdom_model)

alma_add_gtest(test_sim_bullet_robot
  SOURCES test/test_bullet_robot.cpp
  LIBS alma_sim_bullet_robot)
