# Real-time measurement components: fixed-size latency histograms (the loop budget).
add_library(ev4wd_rt STATIC latency_histogram.cpp loop_budget.cpp own_stall.cpp)
target_include_directories(ev4wd_rt PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_rt PUBLIC nlohmann_json::nlohmann_json)
ev4wd_target_defaults(ev4wd_rt)
