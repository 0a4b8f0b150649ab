# The loop budget: the histogram (bucket layout, quantiles against a sorted reference, merge, JSON round trip) and
# the merge of the services' reports; the own-stall tracker (a stall of the loop itself, the lapses that are its
# own).
ev4wd_add_gtest(test_rt test_latency_histogram.cpp test_loop_budget.cpp test_own_stall.cpp)
target_link_libraries(test_rt PRIVATE ev4wd_rt)
