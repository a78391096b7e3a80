cmake_minimum_required(VERSION 3.25)
project(alma VERSION 0.1.0 LANGUAGES C CXX)

# alma: contact-implicit MPC stack for ALMA C (see docs/architecture.md).
# Layout: idl/ (messages), components/<name>/{include,src,test,app,cli}, sim/ (Bullet), hw/ (CAN),
# config/ (robot, launch, scenarios), tests/ (cross-component and end-to-end tests), docs/.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(AlmaHelpers)

option(ALMA_BUILD_TESTS "Build the tests" ON)
option(ALMA_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ALMA_FUZZ "Build the fuzz targets with libFuzzer (clang only); otherwise they replay their corpus" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

if(ALMA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(urdfdom REQUIRED)
find_package(Bullet REQUIRED CONFIGS BulletConfig-float64.cmake)
if(ALMA_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()

# Order follows the dependency order: messages and runtime, model, algorithm libraries, sim and hw, CLI last.
add_subdirectory(idl)
foreach(component paths runtime model ocp_solver planner wbc estimator joint_driver recorder scenario)
  if(EXISTS ${PROJECT_SOURCE_DIR}/components/${component}/CMakeLists.txt)
    add_subdirectory(components/${component})
  endif()
endforeach()
foreach(dir sim hw)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
if(EXISTS ${PROJECT_SOURCE_DIR}/tests/CMakeLists.txt AND ALMA_BUILD_TESTS)
  add_subdirectory(tests)
endif()
# The CLI collects the subcommands every component registered with alma_add_cli_sources().
add_subdirectory(components/cli)
# cmake --install: libraries + headers + package config (alma::*), bin/alma, share/alma (docs/deploy.md).
alma_install_package()
