add_executable(ev4wd-wheel main.cpp)
target_link_libraries(ev4wd-wheel PRIVATE ev4wd_runtime ev4wd_wheelhost)
ev4wd_target_defaults(ev4wd-wheel)
