# ev4wd-optref: offline optimal reference generation (maps and single points), docs/optref.md.
add_executable(ev4wd-optref main.cpp)
target_link_libraries(ev4wd-optref PRIVATE ev4wd_optref ev4wd_sim ev4wd_params ev4wd_scenario CLI11::CLI11 spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json)
ev4wd_target_defaults(ev4wd-optref)
