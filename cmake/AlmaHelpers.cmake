# Helpers shared by every component. Keep this file small.

# Warnings for the project's own targets (never for generated code).
function(alma_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
endfunction()

include(GNUInstallDirs)

# alma_add_library(<name> SOURCES ... [PUBLIC_LIBS ...] [PRIVATE_LIBS ...] [NO_INSTALL])
# A library with include/ as its public include directory. Unless NO_INSTALL (CLI-internal helpers whose
# interface points into the source tree), `cmake --install` installs it and its include/ tree, exported as
# alma::<name without alma_> in the package config (find_package(alma), cmake/almaConfig.cmake.in).
function(alma_add_library name)
  cmake_parse_arguments(ARG "NO_INSTALL" "" "SOURCES;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  add_library(${name} ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_LIBS} PRIVATE ${ARG_PRIVATE_LIBS})
  alma_warnings(${name})
  if(NOT ARG_NO_INSTALL)
    alma_install_library(${name})
    if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include)
      install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
    endif()
  endif()
endfunction()

# alma_install_library(<target>): install a library target into the exported set almaTargets as alma::<short>.
function(alma_install_library target)
  string(REGEX REPLACE "^alma_" "" short ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${short})
  install(TARGETS ${target} EXPORT almaTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

# alma_install_package(): the package config (lib/cmake/alma) and the data (share/alma: config, idl, scripts).
# Called once at the end of the top-level CMakeLists.txt. See docs/deploy.md.
function(alma_install_package)
  include(CMakePackageConfigHelpers)
  set(cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/alma)
  install(EXPORT almaTargets NAMESPACE alma:: DESTINATION ${cmake_dir})
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/almaConfig.cmake.in
    ${PROJECT_BINARY_DIR}/almaConfig.cmake INSTALL_DESTINATION ${cmake_dir} PATH_VARS CMAKE_INSTALL_DATADIR)
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/almaConfigVersion.cmake
    VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/almaConfig.cmake ${PROJECT_BINARY_DIR}/almaConfigVersion.cmake
    DESTINATION ${cmake_dir})
  # Data: share/alma mirrors the source tree's layout, so relative paths in config files (config/robot/...) and
  # scripts/demo.sh work the same from the installed tree (alma::paths::DataDir()).
  set(data_dir ${CMAKE_INSTALL_DATADIR}/alma)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${data_dir}/config
    PATTERN "*.py" EXCLUDE PATTERN "__pycache__" EXCLUDE PATTERN "alma_security" EXCLUDE)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/idl/ DESTINATION ${data_dir}/idl FILES_MATCHING PATTERN "*.idl")
  install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/demo.sh DESTINATION ${data_dir}/scripts)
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
  # `cmake --build B --target alma_fuzzers` builds every fuzz target (scripts/sanitize.sh).
  if(NOT TARGET alma_fuzzers)
    add_custom_target(alma_fuzzers)
  endif()
  add_dependencies(alma_fuzzers ${name})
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
