ev4wd_add_areas(${CMAKE_CURRENT_SOURCE_DIR})
