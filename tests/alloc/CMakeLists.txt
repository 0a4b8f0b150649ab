ev4wd_add_gtest(test_alloc test_even.cpp test_mpc_motor.cpp test_mpc_step.cpp test_mpc_total.cpp test_saturation.cpp test_strategy_options.cpp
                test_degraded_mode.cpp)
target_link_libraries(test_alloc PRIVATE ev4wd_alloc ev4wd_params ev4wd_sim ev4wd_qp_test_support)
target_include_directories(test_alloc PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)

# Its own executable: the allocation counter replaces malloc for the whole binary.
ev4wd_add_gtest(test_mpc_alloc test_mpc_no_allocation.cpp)
target_link_libraries(test_mpc_alloc PRIVATE ev4wd_alloc ev4wd_params ev4wd_test_alloc_counter)
ev4wd_add_gtest(test_map_opt test_map_opt.cpp)
target_link_libraries(test_map_opt PRIVATE ev4wd_alloc ev4wd_optref ev4wd_params ev4wd_sim)
target_compile_definitions(test_map_opt PRIVATE EV4WD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The one table of status-bit names (alloc/status_bits.hpp) against the bits it names, the IDL's fields, the docs
# and summary.json.
ev4wd_add_gtest(test_status_bits test_status_bits.cpp)
target_link_libraries(test_status_bits PRIVATE ev4wd_record ev4wd_idl_c)
target_compile_definitions(test_status_bits PRIVATE EV4WD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Seed 001's MPCA (mpca-slip: the C/GMRES problem, the strategy, its Ipopt reference) and twuo, at the friction limit
# too. The allocation counter replaces malloc for the whole binary.
ev4wd_add_gtest(test_mpca_slip test_mpca_slip_problem.cpp test_mpca_strategy.cpp test_friction_limit.cpp)
target_link_libraries(test_mpca_slip PRIVATE ev4wd_sim ev4wd_alloc ev4wd_params ev4wd_test_alloc_counter)
