# The allocator service's parts: its inputs of the step in progress (lockstep keeps the step's samples, real time the
# latest; what a step still waits for), the tick's bounded wait for the wheel states (the lock released while it
# blocks), what it saw at a tick and the wheel set in the allocation input (ramp, derating, stuck wheels), its loop
# budget's bookkeeping and its options. No DDS.
ev4wd_add_gtest(test_allocator test_inputs.cpp test_tick_wait.cpp test_wheel_inputs.cpp test_budget_options.cpp)
target_link_libraries(test_allocator PRIVATE ev4wd_allocator)
