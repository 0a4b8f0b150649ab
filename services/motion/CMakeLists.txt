add_executable(ev4wd-motion main.cpp)
target_link_libraries(ev4wd-motion PRIVATE ev4wd_runtime)
ev4wd_target_defaults(ev4wd-motion)
