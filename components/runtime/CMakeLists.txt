# Runtime: DDS plumbing (participant, QoS, typed pub/sub), parameters, lifecycle, executor, launch, `alma` commands.
# The only library that includes Fast DDS headers (besides the generated messages). See docs/runtime.md.
alma_add_library(alma_runtime
  SOURCES
    src/participant.cpp src/qos.cpp src/topic_name.cpp src/messages.cpp src/params.cpp src/component.cpp
    src/registry.cpp src/host.cpp src/launch.cpp src/shm.cpp src/demo_components.cpp src/bench.cpp
    src/security.cpp
  PUBLIC_LIBS alma_msgs yaml-cpp Threads::Threads
  PRIVATE_LIBS nlohmann_json::nlohmann_json)

# Test harness for component tests everywhere in the project.
alma_add_library(alma_runtime_testing SOURCES src/testing.cpp PUBLIC_LIBS alma_runtime)
target_compile_definitions(alma_runtime_testing PRIVATE ALMA_BINARY_DIR="${PROJECT_BINARY_DIR}")

alma_add_cli_sources(
  SOURCES cli/runtime_commands.cpp cli/bench_dds.cpp cli/security_commands.cpp cli/bench_rt.cpp
  LIBS alma_runtime nlohmann_json::nlohmann_json)

if(ALMA_BUILD_TESTS)
  add_subdirectory(test)
endif()
