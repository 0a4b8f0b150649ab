# Tests, one subfolder per area: unit tests, and integration tests that start processes.
function(ev4wd_add_gtest name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main)
  ev4wd_target_defaults(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()
ev4wd_add_areas(${CMAKE_CURRENT_SOURCE_DIR})
