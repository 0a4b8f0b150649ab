# What every service shell shares: options and config file, logging, the run protocol (RunControl /
# ServiceStatus), real-time helpers, IDL <-> component conversions and input validation.
add_library(ev4wd_service STATIC options.cpp shell.cpp realtime.cpp)
target_include_directories(ev4wd_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(ev4wd_service PUBLIC ev4wd_dds ev4wd_sim ev4wd_params ev4wd_rt CLI11::CLI11 spdlog::spdlog fmt::fmt
                      Threads::Threads)
ev4wd_target_defaults(ev4wd_service)
