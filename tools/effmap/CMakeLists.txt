add_executable(ev4wd-effmap main.cpp)
target_link_libraries(ev4wd-effmap PRIVATE ev4wd_control ev4wd_params CLI11::CLI11 spdlog::spdlog fmt::fmt)
ev4wd_target_defaults(ev4wd-effmap)
