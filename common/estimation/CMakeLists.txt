# Estimators of what the vehicle does not measure: seed 001's tire slip and longitudinal slip-stiffness estimator
# (eqs. 15-18), run by the mpca-slip strategy on the motors' feedback.
add_library(ev4wd_estimation STATIC slip_estimator.cpp)
target_include_directories(ev4wd_estimation PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_estimation PUBLIC Eigen3::Eigen)
ev4wd_target_defaults(ev4wd_estimation)
