ev4wd_add_gtest(test_params test_params.cpp)
target_link_libraries(test_params PRIVATE ev4wd_params)
target_compile_definitions(test_params PRIVATE EV4WD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
