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

# alma_add_fuzzer(<name> SOURCES ... LIBS ... [CORPUS dir] [SECONDS s])
# A fuzz target for a parser of outside input: SOURCES define
#   extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);
# With -DALMA_FUZZ=ON and clang it links libFuzzer and ctest runs it for SECONDS (default 30) from CORPUS
# (label "fuzz"). Otherwise it links tests/support/fuzz_replay_main.cpp, which replays the CORPUS files and a fixed
# number of deterministic random mutations of them, so every target is compiled and run in the ordinary build too.
function(alma_add_fuzzer name)
  if(NOT ALMA_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "CORPUS;SECONDS" "SOURCES;LIBS" ${ARGN})
  if(NOT ARG_SECONDS)
    set(ARG_SECONDS 30)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  alma_warnings(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  set(corpus_args)
  if(ARG_CORPUS)
    get_filename_component(corpus ${ARG_CORPUS} ABSOLUTE)
    set(corpus_args ${corpus})
  endif()
  if(ALMA_FUZZ)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    set(work ${PROJECT_BINARY_DIR}/fuzz/${name}.corpus)
    file(MAKE_DIRECTORY ${work})
    add_test(NAME fuzz_${name}
      COMMAND ${name} -max_total_time=${ARG_SECONDS} -timeout=10 -rss_limit_mb=2048 ${work} ${corpus_args})
    set_tests_properties(fuzz_${name} PROPERTIES LABELS fuzz TIMEOUT 600)
  else()
    target_link_libraries(${name} PRIVATE alma_fuzz_replay)
    add_test(NAME fuzz_replay_${name} COMMAND ${name} ${corpus_args})
    set_tests_properties(fuzz_replay_${name} PROPERTIES LABELS fuzz_replay TIMEOUT 600)
  endif()
endfunction()
