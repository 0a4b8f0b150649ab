# Seed 001's tire slip estimator (eqs. 15-18): wheel-centre speeds, slip, FFRLS slip stiffness.
ev4wd_add_gtest(test_estimation test_slip_estimator.cpp)
target_link_libraries(test_estimation PRIVATE ev4wd_estimation)
