# Fuzz targets for the parsers of outside input owned by deployment (issue 10, item 7): launch/params YAML, URDF,
# scenario overrides. Sources and corpora live beside each component's tests (<component>/test/fuzz_*.cpp,
# <component>/test/fuzz_corpus/). With -DALMA_FUZZ=ON under clang they run under libFuzzer for SECONDS
# (scripts/sanitize.sh); otherwise the corpus-replay driver runs them in the ordinary test suite.
set(root ${PROJECT_SOURCE_DIR}/components)
if(TARGET alma_runtime)
  alma_add_fuzzer(fuzz_launch SOURCES ${root}/runtime/test/fuzz_launch.cpp LIBS alma_runtime yaml-cpp
    CORPUS ${root}/runtime/test/fuzz_corpus/launch SECONDS 60)
endif()
if(TARGET alma_model)
  alma_add_fuzzer(fuzz_urdf SOURCES ${root}/model/test/fuzz_urdf.cpp LIBS alma_model ${console_bridge_LIBRARIES}
    CORPUS ${root}/model/test/fuzz_corpus/urdf SECONDS 60)
endif()
if(TARGET alma_planner)
  alma_add_fuzzer(fuzz_scenario_overrides SOURCES ${root}/planner/test/fuzz_scenario_overrides.cpp LIBS alma_planner
    CORPUS ${root}/planner/test/fuzz_corpus/overrides SECONDS 60)
endif()
