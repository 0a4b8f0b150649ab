ev4wd_add_gtest(test_seed001
  alloc_counter.cpp
  test_cgmres.cpp
  test_lqr_dyc.cpp
  test_mpca_slip_problem.cpp
  test_slip_estimator.cpp
)
target_link_libraries(test_seed001 PRIVATE ev4wd_seed001)
