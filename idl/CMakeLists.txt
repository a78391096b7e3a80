# Messages: the IDL files here are compiled by fastddsgen at build time into the build tree (never committed).
# Target alma_msgs: the generated types and their PubSubTypes; include as <alma/msg/JointState.h>.
# See docs/messages.md.
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(ALMA_IDL_FILES
  Common Imu JointState JointCommand RobotState ObjectState GaitCommand TaskReference MpcPlan ComponentStatus
  SimClock Grasp)

set(gen_root ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(gen_dir ${gen_root}/alma/msg)
set(idl_paths)
set(gen_sources)
set(gen_headers)
foreach(name ${ALMA_IDL_FILES})
  list(APPEND idl_paths ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl)
  list(APPEND gen_sources ${gen_dir}/${name}.cxx ${gen_dir}/${name}PubSubTypes.cxx)
  list(APPEND gen_headers ${gen_dir}/${name}.h ${gen_dir}/${name}PubSubTypes.h)
endforeach()

# fastddsgen -d DIR fails unless DIR exists: create it first.
add_custom_command(
  OUTPUT ${gen_sources} ${gen_headers}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
  COMMAND ${FASTDDSGEN} -replace -d ${gen_dir} -I ${CMAKE_CURRENT_SOURCE_DIR} ${idl_paths}
  DEPENDS ${idl_paths}
  COMMENT "fastddsgen: generating alma::msg types"
  VERBATIM)

add_library(alma_msgs ${gen_sources} ${gen_headers})
# Generated code is compiled without the project's warning flags.
target_include_directories(alma_msgs SYSTEM PUBLIC $<BUILD_INTERFACE:${gen_root}> $<BUILD_INTERFACE:${gen_dir}>)
target_link_libraries(alma_msgs PUBLIC fastrtps fastcdr)
set_target_properties(alma_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)
# Installed as alma::msgs with the generated headers in include/alma/msg (they include each other by bare name).
target_include_directories(alma_msgs SYSTEM PUBLIC
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/alma/msg>)
alma_install_library(alma_msgs)
install(FILES ${gen_headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/alma/msg)
