# Seed 001 benchmarks (Google Benchmark; not part of ctest).
add_executable(bench_seed001 bench_cgmres.cpp bench_strategy.cpp)
target_link_libraries(bench_seed001 PRIVATE ev4wd_control ev4wd_estimation ev4wd_alloc ev4wd_params benchmark::benchmark)
ev4wd_target_defaults(bench_seed001)
target_include_directories(bench_seed001 PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
