# Helpers shared by every component. Keep this file small.

# Warnings for the project's own targets (never for generated code).
function(alma_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
endfunction()

# alma_add_library(<name> SOURCES ... [PUBLIC_LIBS ...] [PRIVATE_LIBS ...])
# A library with include/ as its public include directory.
function(alma_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  add_library(${name} ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_LIBS} PRIVATE ${ARG_PRIVATE_LIBS})
  alma_warnings(${name})
endfunction()

# alma_add_gtest(<name> SOURCES ... LIBS ... [LABELS ...] [TIMEOUT s])
# One GTest executable registered with ctest (one ctest entry per executable, run from the build dir).
function(alma_add_gtest name)
  if(NOT ALMA_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    ALMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ALMA_BINARY_DIR="${PROJECT_BINARY_DIR}")
  alma_warnings(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${ARG_TIMEOUT})
  if(ARG_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}")
  endif()
endfunction()

# alma_add_cli_sources(SOURCES ... LIBS ...)
# Adds subcommand sources to the `alma` CLI. Each source registers its commands with ALMA_CLI_COMMAND
# (see components/cli/include/alma/cli/registry.hpp). Called from a component's CMakeLists.txt.
function(alma_add_cli_sources)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  foreach(src ${ARG_SOURCES})
    get_filename_component(abs ${src} ABSOLUTE)
    set_property(GLOBAL APPEND PROPERTY ALMA_CLI_SOURCES ${abs})
  endforeach()
  set_property(GLOBAL APPEND PROPERTY ALMA_CLI_LIBS ${ARG_LIBS})
endfunction()
