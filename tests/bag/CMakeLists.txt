# Validation of recorded files with the readers Foxglove uses (npm, test-only; see docs/bag.md).
if(TARGET recorder_synthetic_stack)  # alma is defined later (components/cli); resolved at generate time
  add_test(NAME bag_foxglove_validation
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_validation.sh $<TARGET_FILE:alma>
            $<TARGET_FILE:recorder_synthetic_stack> 10 zstd lz4)
  set_tests_properties(bag_foxglove_validation PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS recorder)
endif()
