# The loop budget: the histogram (bucket layout, quantiles against a sorted reference, merge, JSON round trip) and
# the merge of the services' reports.
ev4wd_add_gtest(test_rt test_latency_histogram.cpp test_loop_budget.cpp)
target_link_libraries(test_rt PRIVATE ev4wd_rt)
