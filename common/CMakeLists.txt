# The ev4wd libraries, one per subfolder (ev4wd_<area>). Include root is common/: #include "model/pmsm.hpp".
set(EV4WD_COMMON_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "include root of the ev4wd libraries")
ev4wd_add_areas(${CMAKE_CURRENT_SOURCE_DIR})
