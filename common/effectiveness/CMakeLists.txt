# What the four wheels can give (seed 000 eq. 7): the effectiveness matrix, the attainable set of the wheels' torque
# boxes and the cut of a demand to it (the degraded-mode policy). One library for the strategies, their shared guard
# (alloc/registry.cpp) and the energy bound (optref/bound.hpp).
add_library(ev4wd_effectiveness STATIC demand_cut.cpp)
target_include_directories(ev4wd_effectiveness PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_effectiveness PUBLIC ev4wd_model Eigen3::Eigen)
ev4wd_target_defaults(ev4wd_effectiveness)
