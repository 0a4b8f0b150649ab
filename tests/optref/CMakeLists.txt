ev4wd_add_gtest(test_optref test_allocation.cpp test_optimal_map.cpp)
target_link_libraries(test_optref PRIVATE ev4wd_optref)
ev4wd_add_gtest(test_optref_bound test_bound.cpp)
target_link_libraries(test_optref_bound PRIVATE ev4wd_optref ev4wd_params ev4wd_scenario)

# Bound below even's energy on accel-lanechange-decel; map refused for a changed parameter file (command line).
add_test(NAME ev4wd_optref_cli_bound_and_fingerprint
         COMMAND ${CMAKE_COMMAND} -DOPTREF=$<TARGET_FILE:ev4wd-optref> -DSIM=$<TARGET_FILE:ev4wd-sim>
                 -DPARAMS=${PROJECT_SOURCE_DIR}/deploy/params/vehicle-a.yaml -DOUT=${CMAKE_CURRENT_BINARY_DIR}/cli-bound
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_bound_test.cmake)
set_tests_properties(ev4wd_optref_cli_bound_and_fingerprint PROPERTIES LABELS process)
