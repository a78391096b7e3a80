# Hardware: CAN bus layer, actuator protocol codec, actuator emulator.
foreach(part can emulator)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
