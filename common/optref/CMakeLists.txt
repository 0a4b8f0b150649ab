# Offline optimal reference generation: the loss-minimising steady-state torque allocation (Ipopt) and maps of it.
add_library(ev4wd_optref STATIC
  allocation_problem.cpp
  allocation_solver.cpp
  vehicle_setup.cpp
  bound.cpp
  optimal_map.cpp
)
target_include_directories(ev4wd_optref PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_optref PUBLIC ev4wd_model ev4wd_effectiveness ev4wd_params ev4wd_control ev4wd_scenario nlohmann_json::nlohmann_json PRIVATE PkgConfig::IPOPT)
ev4wd_target_defaults(ev4wd_optref)
