ev4wd_add_gtest(test_model test_pmsm.cpp)
target_link_libraries(test_model PRIVATE ev4wd_model)
