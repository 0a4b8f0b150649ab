# Which wheels the allocation uses, in real time: the admission and rejoin rule for a wheel that dropped out, the
# tick's wheel set (liveliness, freshness, own stalls, self-reported faults) and the log of losses and readmissions.
add_library(ev4wd_wheelset STATIC wheel_loss_log.cpp wheel_admission.cpp wheel_set.cpp)
target_include_directories(ev4wd_wheelset PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_wheelset PUBLIC ev4wd_runtime ev4wd_control ev4wd_rt nlohmann_json::nlohmann_json)
ev4wd_target_defaults(ev4wd_wheelset)
