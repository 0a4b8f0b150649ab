add_executable(ev4wd-recorder main.cpp)
target_link_libraries(ev4wd-recorder PRIVATE ev4wd_recorder ev4wd_runtime)
ev4wd_target_defaults(ev4wd-recorder)
