# Seed 001 benchmarks (Google Benchmark; not part of ctest).
add_executable(bench_seed001 bench_cgmres.cpp)
target_link_libraries(bench_seed001 PRIVATE ev4wd_seed001 benchmark::benchmark)
ev4wd_target_defaults(bench_seed001)
