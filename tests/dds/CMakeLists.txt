# DDS layer tests: one-process round trips, and two-process liveliness/shutdown tests with a helper executable.
ev4wd_add_gtest(test_dds LABEL process test_roundtrip.cpp test_two_process.cpp test_staleness.cpp test_deploy.cpp test_transport.cpp)
target_link_libraries(test_dds PRIVATE ev4wd_dds ev4wd_launch)

# The helper the two-process tests start (launch::Process) and kill: publishes WheelState as one wheel.
add_executable(ev4wd_dds_test_publisher dds_test_publisher.cpp)
target_link_libraries(ev4wd_dds_test_publisher PRIVATE ev4wd_dds)
ev4wd_target_defaults(ev4wd_dds_test_publisher)
add_dependencies(test_dds ev4wd_dds_test_publisher)
target_compile_definitions(test_dds PRIVATE
  EV4WD_DDS_TEST_PUBLISHER="$<TARGET_FILE:ev4wd_dds_test_publisher>"
  EV4WD_DEPLOY_CYCLONEDDS_DIR="${PROJECT_SOURCE_DIR}/deploy/cyclonedds")

# No allocation on the control path: malloc is interposed, so this test has its own executable.
ev4wd_add_gtest(test_dds_alloc test_no_alloc.cpp)
target_link_libraries(test_dds_alloc PRIVATE ev4wd_dds ev4wd_test_alloc_counter)

# Cyclone's thread settings checked before a participant (one process; the death test re-executes itself).
ev4wd_add_gtest(test_dds_thread_config test_thread_config.cpp)
target_link_libraries(test_dds_thread_config PRIVATE ev4wd_dds)
