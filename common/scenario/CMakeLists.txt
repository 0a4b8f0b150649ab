# Maneuvers as data: built-ins, CSV drive cycles and YAML maneuver files.
add_library(ev4wd_scenario STATIC maneuver.cpp)
target_include_directories(ev4wd_scenario PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_scenario PRIVATE yaml-cpp)
ev4wd_target_defaults(ev4wd_scenario)
