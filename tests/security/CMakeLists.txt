# DDS Security (docs/security.md): the PKI script, a secured lockstep run against ev4wd-sim, attacks on a secured
# real-time wheel, least privilege and expired permissions. Each test makes its PKI with deploy/security/make-pki in
# a temporary directory (EC keys: fast). The real-time wheel tests need the machine to themselves (RUN_SERIAL).
add_executable(test_security test_security.cpp)
target_link_libraries(test_security PRIVATE GTest::gtest GTest::gtest_main ev4wd_runtime nlohmann_json::nlohmann_json)
ev4wd_target_defaults(test_security)
gtest_discover_tests(test_security DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE TIMEOUT 600 LABELS realtime)
add_dependencies(test_security ev4wd-launch ev4wd-sim ev4wd-plant ev4wd-motion ev4wd-allocator ev4wd-wheel
                 ev4wd-recorder ev4wd-spy)
target_compile_definitions(test_security PRIVATE
  EV4WD_BIN_DIR="$<TARGET_FILE_DIR:ev4wd-launch>"
  EV4WD_CYCLONEDDS_DIR="${PROJECT_SOURCE_DIR}/deploy/cyclonedds"
  EV4WD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
