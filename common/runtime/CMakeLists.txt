# The services' runtime: options and config file, logging, the run protocol (RunControl / ServiceStatus), real-time
# helpers, IDL <-> component conversions and input validation. Every service and tool links it; it links no solver.
add_library(ev4wd_runtime STATIC options.cpp shell.cpp realtime.cpp convert.cpp)
target_include_directories(ev4wd_runtime PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_runtime PUBLIC ev4wd_dds ev4wd_record ev4wd_params ev4wd_rt CLI11::CLI11 spdlog::spdlog fmt::fmt
                      Threads::Threads)
ev4wd_target_defaults(ev4wd_runtime)
