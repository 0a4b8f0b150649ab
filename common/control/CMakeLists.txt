# Control: FOC, the wheel unit (inverter proxy) and the inverter backends (inverter: simulated drive, fault
# injection), the motion layer (driver, reference model, upper controller:
# the P yaw controller or seed 001's LQR direct-yaw-moment control, lqr_dyc with its Riccati solver).
add_library(ev4wd_control STATIC foc.cpp drive_limits.cpp wheel_unit.cpp inverter.cpp motion.cpp lqr_dyc.cpp riccati.cpp)
target_include_directories(ev4wd_control PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_control PUBLIC ev4wd_model ev4wd_scenario Eigen3::Eigen)
ev4wd_target_defaults(ev4wd_control)
