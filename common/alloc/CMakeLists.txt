# Allocation strategies behind one interface (the wheel effectiveness model is ev4wd_effectiveness).
add_library(ev4wd_alloc STATIC pseudo_inverse.cpp even.cpp registry.cpp static_qp.cpp mpc_motor.cpp mpc_motor_params.cpp
  mpc_total.cpp mpca_slip.cpp mpca_slip_problem.cpp mpca_slip_reference.cpp twuo.cpp map_opt.cpp)
target_include_directories(ev4wd_alloc PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_alloc PUBLIC ev4wd_model ev4wd_effectiveness ev4wd_control ev4wd_solver ev4wd_estimation ev4wd_optref ev4wd_params
                      PRIVATE PkgConfig::IPOPT)
ev4wd_target_defaults(ev4wd_alloc)
