# The allocator's wheel set in real time: the rejoin rule (short staleness back at once, a lost wheel after
# kRejoinStates healthy distinct states, the ramp), the per-tick choice (own stalls, drive faults) and the loss log.
ev4wd_add_gtest(test_wheelset test_wheel_admission.cpp test_wheel_set.cpp test_wheel_loss_log.cpp)
target_link_libraries(test_wheelset PRIVATE ev4wd_wheelset)
