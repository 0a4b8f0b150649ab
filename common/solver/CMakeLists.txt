# Dense convex QP solver (Goldfarb-Idnani dual active set) for the MPC, and its QP dump (docs/qp-solver.md); the
# header-only C/GMRES nonlinear MPC solver (Ohtsuka 2004, as seed 001 uses it: cgmres.hpp) and its log barriers.
add_library(ev4wd_solver STATIC
  qp.cpp
  qp_recorder.cpp
  qp_types.cpp
)
target_include_directories(ev4wd_solver PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_solver PUBLIC Eigen3::Eigen)
ev4wd_target_defaults(ev4wd_solver)
