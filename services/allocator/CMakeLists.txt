add_executable(ev4wd-allocator main.cpp)
target_link_libraries(ev4wd-allocator PRIVATE ev4wd_allocator ev4wd_runtime ev4wd_wheelset ev4wd_alloc)
ev4wd_target_defaults(ev4wd-allocator)
