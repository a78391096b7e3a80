# CAN layer: the actuator protocol codec (pure functions), the bus interface with its SocketCAN and user-space
# backends, the bus/actuator config and the bus-load arithmetic (docs/can-protocol.md).
alma_add_library(alma_can
  SOURCES src/protocol.cpp src/bus.cpp src/user_bus.cpp src/socketcan_bus.cpp src/config.cpp
  PRIVATE_LIBS alma_runtime yaml-cpp)

alma_add_gtest(test_can_codec
  SOURCES test/test_can_codec.cpp
  LIBS alma_can yaml-cpp alma_runtime
  LABELS can)
alma_add_gtest(test_can_bus
  SOURCES test/test_can_bus.cpp
  LIBS alma_can
  LABELS can
  TIMEOUT 120)

# The decoder against arbitrary frames (libFuzzer under ALMA_FUZZ, corpus replay otherwise).
alma_add_fuzzer(fuzz_can_decode
  SOURCES fuzz/fuzz_can_decode.cpp
  LIBS alma_can
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus
  SECONDS 20)

# `alma can dump`, `alma can send`.
alma_add_cli_sources(SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/cli/can_command.cpp LIBS alma_can)

if(TARGET alma_runtime_testing)
  alma_add_gtest(test_can_cli
    SOURCES test/test_can_cli.cpp
    LIBS alma_runtime_testing nlohmann_json::nlohmann_json
    LABELS can
    TIMEOUT 120)
endif()
