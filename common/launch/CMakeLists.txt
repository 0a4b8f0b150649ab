# The launcher's library: process supervision (spawn, reap, signal, stop with a timeout), used by the launcher,
# ev4wd-chaos and the tests.
add_library(ev4wd_launch STATIC process.cpp)
target_include_directories(ev4wd_launch PUBLIC ${EV4WD_COMMON_DIR})
ev4wd_target_defaults(ev4wd_launch)
