# The recorder service's intake: its keep-all readers of every per-step topic, the wheels' liveliness and its own
# stalls, and each received sample validated, converted and fed to the RecordAssembler (common/sim), which rebuilds
# the records. services/recorder wires it to the trace and summary.json.
add_library(ev4wd_recorder STATIC record_intake.cpp)
target_include_directories(ev4wd_recorder PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_recorder PUBLIC ev4wd_runtime ev4wd_record)
ev4wd_target_defaults(ev4wd_recorder)
