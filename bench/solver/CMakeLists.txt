# QP solver benchmark (not in ctest): build/bin/bench_solver --benchmark_counters_tabular=true
add_executable(bench_solver
  bench_qp.cpp
  mpc_qp_family.cpp
)
target_link_libraries(bench_solver PRIVATE ev4wd_solver ev4wd_qp_test_support benchmark::benchmark)
ev4wd_target_defaults(bench_solver)
