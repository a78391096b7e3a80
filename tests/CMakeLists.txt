# Cross-component and end-to-end tests. Each subfolder with a CMakeLists.txt is added; the network-namespace
# test of the transport default is registered here.
file(GLOB alma_test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${alma_test_dirs})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# `alma launch` inside a network namespace with a veth: no packet may leave through the veth (skips when
# namespaces are not permitted, e.g. without root).
add_test(NAME network_netns_loopback_only
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/network/netns_loopback_only.sh $<TARGET_FILE:alma>
          ${PROJECT_SOURCE_DIR}/config/launch/demo_talker_listener.yaml 6)
set_tests_properties(network_netns_loopback_only PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS network)
