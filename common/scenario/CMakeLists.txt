# Maneuvers as data: built-ins and CSV drive cycles.
add_library(ev4wd_scenario STATIC maneuver.cpp)
target_include_directories(ev4wd_scenario PUBLIC ${EV4WD_COMMON_DIR})
ev4wd_target_defaults(ev4wd_scenario)
