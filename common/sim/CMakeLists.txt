# One run: its setup (SimConfig), the stages of a step (the one wiring), its record (energy ledger, summary.json,
# traces, the distributed record's assembly): what every process needs, the wheel, the recorder and the tools
# included. It links no strategy and no solver.
add_library(ev4wd_record STATIC sim_config.cpp stages.cpp ledger.cpp summary.cpp trace.cpp record_assembler.cpp)
target_include_directories(ev4wd_record PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_record PUBLIC ev4wd_control ev4wd_model ev4wd_scenario ev4wd_params nlohmann_json::nlohmann_json
                      PRIVATE fmt::fmt PkgConfig::MATIO)
ev4wd_target_defaults(ev4wd_record)
# The single-process wiring (ev4wd-sim): the strategies by name, hence the solvers.
add_library(ev4wd_sim STATIC simulation.cpp)
target_include_directories(ev4wd_sim PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_sim PUBLIC ev4wd_record ev4wd_alloc)
ev4wd_target_defaults(ev4wd_sim)
