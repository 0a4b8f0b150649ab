# QP solver tests: Ipopt reference (a small TNLP), random QP generators, and the test executable.
add_library(ev4wd_qp_test_support STATIC
  ipopt_reference.cpp
  random_qp.cpp
)
target_include_directories(ev4wd_qp_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ev4wd_qp_test_support PUBLIC ev4wd_solver PkgConfig::IPOPT)
ev4wd_target_defaults(ev4wd_qp_test_support)

ev4wd_add_gtest(test_solver
  test_qp_behaviour.cpp
  test_qp_no_allocation.cpp
  test_qp_recorder.cpp
  test_qp_vs_ipopt.cpp
  test_cgmres.cpp
)
target_link_libraries(test_solver PRIVATE ev4wd_qp_test_support ev4wd_test_alloc_counter)
