# The wheel host: the --wheel list, one process hosting one or four wheels (each steps as it would alone), and
# the fault signal's per-wheel values, and a hosted wheel's command intake.
ev4wd_add_gtest(test_wheelhost test_wheel_host.cpp test_fault_signal.cpp test_command_intake.cpp)
target_link_libraries(test_wheelhost PRIVATE ev4wd_wheelhost ev4wd_params)
