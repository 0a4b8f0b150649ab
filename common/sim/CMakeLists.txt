# The single-process wiring, energy ledger, summary.json and traces.
add_library(ev4wd_sim STATIC simulation.cpp ledger.cpp summary.cpp trace.cpp record_assembler.cpp)
target_include_directories(ev4wd_sim PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_sim PUBLIC ev4wd_alloc ev4wd_control ev4wd_model ev4wd_scenario nlohmann_json::nlohmann_json
                      PRIVATE fmt::fmt PkgConfig::MATIO)
ev4wd_target_defaults(ev4wd_sim)
