ev4wd_add_gtest(test_seed001
  test_cgmres.cpp
  test_lqr_dyc.cpp
  test_mpca_slip_problem.cpp
  test_slip_estimator.cpp
)
target_link_libraries(test_seed001 PRIVATE ev4wd_seed001 ev4wd_test_alloc_counter)

# The seed 001 strategies in the simulator (mpca-slip, its Ipopt reference, twuo) and the LQR upper controller.
ev4wd_add_gtest(test_seed001_sim
  test_mpca_strategy.cpp
  test_friction_limit.cpp
  test_dlc_gates.cpp
)
target_link_libraries(test_seed001_sim PRIVATE ev4wd_sim ev4wd_alloc ev4wd_params ev4wd_test_alloc_counter)
