# The options every service shares: bad values are refused at parse time with a short message.
ev4wd_add_gtest(test_shell_options test_options.cpp)
target_link_libraries(test_shell_options PRIVATE ev4wd_runtime)
# Every IDL <-> component conversion: values pass unchanged, modes both ways, the wheel's powers from the DC bus.
ev4wd_add_gtest(test_convert test_convert.cpp)
target_link_libraries(test_convert PRIVATE ev4wd_runtime)
