# The allocator service's parts around its strategy: its options, its DDS endpoints, its inputs of the step in
# progress, the tick's wait for the wheel states, what it saw at a tick and the tick's wheel set in the allocation
# input, its part of the loop budget. services/allocator wires them.
add_library(ev4wd_allocator STATIC endpoints.cpp inputs.cpp options.cpp wheel_inputs.cpp)
target_include_directories(ev4wd_allocator PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_allocator PUBLIC ev4wd_runtime ev4wd_wheelset ev4wd_alloc ev4wd_control)
ev4wd_target_defaults(ev4wd_allocator)
