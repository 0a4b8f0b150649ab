# Allocation strategies behind one interface, and the wheel effectiveness model.
add_library(ev4wd_alloc STATIC effectiveness.cpp even.cpp registry.cpp static_qp.cpp mpc_motor.cpp)
target_include_directories(ev4wd_alloc PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_alloc PUBLIC ev4wd_model ev4wd_control ev4wd_solver)
ev4wd_target_defaults(ev4wd_alloc)
