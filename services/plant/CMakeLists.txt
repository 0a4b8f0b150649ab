add_executable(ev4wd-plant main.cpp)
target_link_libraries(ev4wd-plant PRIVATE ev4wd_runtime)
ev4wd_target_defaults(ev4wd-plant)
