# alma_paths: where the stack finds config/, idl/ and scripts/ (build tree or installed tree). No dependencies.
alma_add_library(alma_paths SOURCES src/data_dir.cpp)
target_compile_definitions(alma_paths PRIVATE
  ALMA_PATHS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ALMA_PATHS_INSTALL_DATA_DIR="${CMAKE_INSTALL_PREFIX}/share/alma")

alma_add_gtest(paths_test SOURCES test/data_dir_test.cpp LIBS alma_paths LABELS paths TIMEOUT 60)
