# Bullet simulation: the robot builder (URDF -> btMultiBody) and the world (scene objects, sensors, stepping).
foreach(part bullet_robot world)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
