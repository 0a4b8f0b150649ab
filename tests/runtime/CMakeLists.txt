# The options every service shares: bad values are refused at parse time with a short message.
ev4wd_add_gtest(test_shell_options test_options.cpp)
target_link_libraries(test_shell_options PRIVATE ev4wd_runtime)
