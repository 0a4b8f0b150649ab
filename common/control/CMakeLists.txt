# Control: FOC, the wheel unit and the inverter backends (the inverter proxy, fault injection), the motion layer
# (driver, reference model, upper controller).
add_library(ev4wd_control STATIC attainable.cpp foc.cpp drive_limits.cpp wheel_unit.cpp inverter.cpp motion.cpp)
target_include_directories(ev4wd_control PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_control PUBLIC ev4wd_model ev4wd_scenario ev4wd_seed001)
ev4wd_target_defaults(ev4wd_control)
