# Seed 001 numerical components: LQR direct-yaw-moment control, tire slip estimator, C/GMRES, log barriers.
add_library(ev4wd_seed001 STATIC
  lqr_dyc.cpp
  riccati.cpp
  slip_estimator.cpp
  mpca_slip_problem.cpp
)
target_include_directories(ev4wd_seed001 PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_seed001 PUBLIC Eigen3::Eigen)
ev4wd_target_defaults(ev4wd_seed001)
