# Parameter presets, fingerprints and YAML parameter files.
add_library(ev4wd_params STATIC presets.cpp params_io.cpp)
target_include_directories(ev4wd_params PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_params PUBLIC ev4wd_model PRIVATE yaml-cpp fmt::fmt)
ev4wd_target_defaults(ev4wd_params)
