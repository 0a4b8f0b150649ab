add_executable(ev4wd-sim main.cpp)
target_link_libraries(ev4wd-sim PRIVATE ev4wd_sim ev4wd_params CLI11::CLI11 spdlog::spdlog fmt::fmt)
ev4wd_target_defaults(ev4wd-sim)
