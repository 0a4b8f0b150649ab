# mpc-motor step benchmark (not in ctest): build/bin/bench_mpc_motor --benchmark_counters_tabular=true
add_executable(bench_mpc_motor bench_mpc_motor.cpp)
target_link_libraries(bench_mpc_motor PRIVATE ev4wd_sim ev4wd_params ev4wd_qp_test_support benchmark::benchmark)
ev4wd_target_defaults(bench_mpc_motor)
