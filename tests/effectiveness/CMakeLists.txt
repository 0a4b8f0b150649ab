# The effectiveness library: eq. 7, the attainable set of the wheels' torque boxes, and the cut of a demand to it.
ev4wd_add_gtest(test_effectiveness test_eq7.cpp test_attainable_set.cpp test_demand_cut.cpp)
target_link_libraries(test_effectiveness PRIVATE ev4wd_effectiveness)
