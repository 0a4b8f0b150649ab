ev4wd_add_gtest(test_sim test_simulation.cpp test_stages.cpp test_record_assembler.cpp test_output_files.cpp test_dlc_gates.cpp)
target_link_libraries(test_sim PRIVATE ev4wd_sim ev4wd_params PkgConfig::MATIO)

# The command line itself: a real run writes summary.json; bad input is a clear error with a non-zero exit.
add_test(NAME ev4wd_sim_cli_writes_summary
         COMMAND ${CMAKE_COMMAND} -DSIM=$<TARGET_FILE:ev4wd-sim> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/cli-out
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.cmake)
set_tests_properties(ev4wd_sim_cli_writes_summary PROPERTIES LABELS process)
