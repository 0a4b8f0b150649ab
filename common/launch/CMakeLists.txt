# The launcher's library: its options, process supervision (spawn, reap, signal, stop with a timeout; also used by
# ev4wd-chaos and the tests) and the run protocol as phases over one Run (prepare, probe, start, barrier, RUN_START,
# watch, stop, merge). ev4wd-launch's main() calls the phases.
add_library(ev4wd_launch STATIC process.cpp options.cpp prepare.cpp probe.cpp start.cpp protocol.cpp watch.cpp
            merge.cpp)
target_include_directories(ev4wd_launch PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_launch PUBLIC ev4wd_runtime nlohmann_json::nlohmann_json PRIVATE ev4wd_alloc)
ev4wd_target_defaults(ev4wd_launch)
