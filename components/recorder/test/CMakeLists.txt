alma_add_gtest(recorder_mcap_test SOURCES mcap_test.cpp LIBS alma_recorder LABELS recorder TIMEOUT 120)
alma_add_fuzzer(fuzz_mcap_reader SOURCES fuzz_mcap_reader.cpp LIBS alma_recorder
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_corpus SECONDS 30)
