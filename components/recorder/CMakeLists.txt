# Recorder (issue 7): MCAP writer/reader (library alma_recorder, no DDS), the DDS side (alma_recorder_dds: raw CDR
# readers/writers, discovery, play, decode) and the `alma bag` commands. See docs/bag.md.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ALMA_ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(ALMA_LZ4 REQUIRED IMPORTED_TARGET liblz4)

# The message IDL, embedded at configure time (re-run when an .idl changes) for the MCAP Schema records.
set(idl_entries "")
file(GLOB alma_idl_files ${PROJECT_SOURCE_DIR}/idl/*.idl)
list(SORT alma_idl_files)
foreach(idl ${alma_idl_files})
  get_filename_component(idl_name ${idl} NAME)
  file(READ ${idl} idl_text)
  string(APPEND idl_entries "      {\"${idl_name}\", R\"alma_idl(${idl_text})alma_idl\"},\n")
endforeach()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${alma_idl_files})
set(ALMA_IDL_ENTRIES "${idl_entries}")
configure_file(src/idl_embedded.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/idl_embedded.cpp @ONLY)

alma_add_library(alma_recorder
  SOURCES src/crc32.cpp src/compression.cpp src/mcap_writer.cpp src/mcap_reader.cpp src/recover.cpp
          src/idl_schemas.cpp src/flatten.cpp src/bag_info.cpp ${CMAKE_CURRENT_BINARY_DIR}/idl_embedded.cpp
  PRIVATE_LIBS PkgConfig::ALMA_ZSTD PkgConfig::ALMA_LZ4 nlohmann_json::nlohmann_json)

# DDS side. It builds its participants with the runtime's transport QoS (runtime-private header).
alma_add_library(alma_recorder_dds
  SOURCES dds/src/recorder.cpp dds/src/player.cpp dds/src/qos_metadata.cpp
  PUBLIC_LIBS alma_recorder alma_runtime
  PRIVATE_LIBS fastrtps fastcdr)
target_include_directories(alma_recorder_dds PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/dds/include>)
target_include_directories(alma_recorder_dds PRIVATE ${PROJECT_SOURCE_DIR}/components/runtime/src)

alma_add_cli_sources(
  SOURCES cli/bag_commands.cpp cli/bench_bag.cpp
  LIBS alma_recorder_dds nlohmann_json::nlohmann_json)

if(ALMA_BUILD_TESTS)
  add_subdirectory(test)
endif()
