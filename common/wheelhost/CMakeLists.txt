# One wheel process hosting one or several wheels (ev4wd-wheel --wheel fl,fr,rl,rr): each wheel's inverter backend
# (the simulated PMSM drive behind the fault injector), its steps, the fault signal that sets the faults, and each
# hosted wheel's DDS endpoints (the process's: wheel_endpoints) and its command intake (checks, counts, the commands a
# real-time tick applies).
add_library(ev4wd_wheelhost STATIC wheel_host.cpp fault_signal.cpp hosted_wheel.cpp command_intake.cpp wheel_endpoints.cpp
            options.cpp)
target_include_directories(ev4wd_wheelhost PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_wheelhost PUBLIC ev4wd_control ev4wd_record ev4wd_runtime)
ev4wd_target_defaults(ev4wd_wheelhost)
