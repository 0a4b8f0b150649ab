ev4wd_add_gtest(test_scenario test_maneuver.cpp)
target_link_libraries(test_scenario PRIVATE ev4wd_scenario)
target_compile_definitions(test_scenario PRIVATE EV4WD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
