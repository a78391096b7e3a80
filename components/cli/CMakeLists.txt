# The `alma` CLI: main.cpp plus every subcommand source that components registered with alma_add_cli_sources().
get_property(cli_sources GLOBAL PROPERTY ALMA_CLI_SOURCES)
get_property(cli_libs GLOBAL PROPERTY ALMA_CLI_LIBS)
add_executable(alma src/main.cpp ${cli_sources})
target_include_directories(alma PRIVATE include)
target_link_libraries(alma PRIVATE CLI11::CLI11 alma_paths ${cli_libs})
alma_warnings(alma)
install(TARGETS alma RUNTIME DESTINATION bin)
