# Maneuvers as data, one idea per file: the curves they are made of (curves.cpp), the built-ins (builtin.cpp), CSV
# drive cycles (drive_cycle_csv.cpp), YAML maneuver files (maneuver_yaml.cpp), the ISO 3888-1 cone lanes
# (iso3888.cpp); load_maneuver (maneuver.cpp) picks one by name or file.
# Built-in drive cycles tabulated at 1 Hz are kept as the CSV files in data/ (with their source in the header) and
# compiled in as text, so that the built-in and the file give the same cycle through the same parser.
set(EV4WD_WLTC_CSV ${CMAKE_CURRENT_SOURCE_DIR}/data/wltc-class3b.csv)
file(READ ${EV4WD_WLTC_CSV} EV4WD_WLTC_CSV_TEXT)
configure_file(builtin_cycles.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/builtin_cycles.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${EV4WD_WLTC_CSV})
add_library(ev4wd_scenario STATIC curves.cpp builtin.cpp drive_cycle_csv.cpp maneuver_yaml.cpp iso3888.cpp maneuver.cpp
            ${CMAKE_CURRENT_BINARY_DIR}/builtin_cycles.cpp)
target_include_directories(ev4wd_scenario PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_scenario PRIVATE yaml-cpp)
ev4wd_target_defaults(ev4wd_scenario)
