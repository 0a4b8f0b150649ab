# FOC, drive limits, the motion layer (controller, reference model, governor), the LQR yaw controller, wheel faults, the
# inverter backends (the fault injector on a test double and on the simulated drive).
ev4wd_add_gtest(test_control test_foc.cpp test_drive_limits.cpp test_motion.cpp test_reference_governor.cpp
                test_lqr_dyc.cpp test_wheel_fault.cpp test_inverter.cpp)
target_link_libraries(test_control PRIVATE ev4wd_control ev4wd_params ev4wd_test_alloc_counter)
