# ev4wd-chaos: campaigns, the report's readers and metrics and its report of a stop of another service without processes (test_chaos; the degraded
# mode it provokes is tested where it lives, tests/alloc and tests/control), and the tool against the real system
# (test_chaos_rt: real time, each test has the machine to itself), with the stops of the allocator, the plant,
# motion and the recorder that each must take as its own stall (test_chaos_own_stall.cpp).
ev4wd_add_gtest(test_chaos test_campaign.cpp test_report_stops.cpp test_report_metrics.cpp)
target_link_libraries(test_chaos PRIVATE ev4wd_chaos ev4wd_alloc ev4wd_params)

add_executable(test_chaos_rt test_chaos_live.cpp test_chaos_own_stall.cpp)
target_link_libraries(test_chaos_rt PRIVATE GTest::gtest GTest::gtest_main ev4wd_control nlohmann_json::nlohmann_json)
target_include_directories(test_chaos_rt PRIVATE ${PROJECT_SOURCE_DIR}/tests/services ${EV4WD_COMMON_DIR})
ev4wd_target_defaults(test_chaos_rt)
gtest_discover_tests(test_chaos_rt DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE TIMEOUT 300 LABELS realtime)
add_dependencies(test_chaos_rt ev4wd-chaos ev4wd-launch ev4wd-plant ev4wd-motion ev4wd-allocator ev4wd-wheel
                 ev4wd-recorder)
target_compile_definitions(test_chaos_rt PRIVATE
  EV4WD_BIN_DIR="$<TARGET_FILE_DIR:ev4wd-launch>"
  EV4WD_CYCLONEDDS_DIR="${PROJECT_SOURCE_DIR}/deploy/cyclonedds")
target_include_directories(test_chaos PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
