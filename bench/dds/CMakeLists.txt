# The wake-up study (docs/dds.md): multi-process ring / vehicle-shaped lockstep chains over Cyclone DDS.
# Not ctest: run bench/dds/wakeup_study.sh (or ev4wd_dds_ring directly).
add_executable(ev4wd_dds_ring ring.cpp)
target_link_libraries(ev4wd_dds_ring PRIVATE ev4wd_dds)
ev4wd_target_defaults(ev4wd_dds_ring)

# In-process cost of write + take per topic type (serialisation, reader cache), Google Benchmark.
add_executable(ev4wd_dds_local_bench local_bench.cpp)
target_link_libraries(ev4wd_dds_local_bench PRIVATE ev4wd_dds benchmark::benchmark)
ev4wd_target_defaults(ev4wd_dds_local_bench)
