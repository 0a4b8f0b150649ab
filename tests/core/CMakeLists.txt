# The vocabulary every component shares (common/core, headers only): an enum's names as one table.
ev4wd_add_gtest(test_core test_names.cpp)
target_include_directories(test_core PRIVATE ${EV4WD_COMMON_DIR})
