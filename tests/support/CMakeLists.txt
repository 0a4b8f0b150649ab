# Shared test support: the allocation counter (an object library: it must be linked into the executable itself).
add_library(ev4wd_test_alloc_counter OBJECT alloc_counter.cpp)
target_include_directories(ev4wd_test_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
ev4wd_target_defaults(ev4wd_test_alloc_counter)
