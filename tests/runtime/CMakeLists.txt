# The options every service shares: bad values are refused at parse time with a short message.
ev4wd_add_gtest(test_shell_options test_options.cpp)
target_link_libraries(test_shell_options PRIVATE ev4wd_runtime)
# Every IDL <-> component conversion: values pass unchanged, modes both ways, the wheel's powers from the DC bus.
ev4wd_add_gtest(test_convert test_convert.cpp)
target_link_libraries(test_convert PRIVATE ev4wd_runtime)
# A real-time loop's ticks: the run's timer (epoch, period, phase), late wake-ups booked and counted.
ev4wd_add_gtest(test_ticks test_ticks.cpp)
target_link_libraries(test_ticks PRIVATE ev4wd_runtime)

# Only the binaries that solve (ev4wd-allocator, ev4wd-sim, ev4wd-optref) link Ipopt: the wheel, the recorder, the
# spy and ev4wd-chaos take the runtime and the record, not the strategies.
add_test(NAME Runtime.BinariesThatSolveNothingLinkNoSolver
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/linked_solvers.sh $<TARGET_FILE_DIR:ev4wd-wheel> ev4wd-wheel ev4wd-recorder
                 ev4wd-spy ev4wd-chaos ev4wd-plant ev4wd-motion)
