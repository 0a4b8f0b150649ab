# Integration tests of the distributed system: they start the real service processes (through the launcher or
# one by one) on a private domain id and always reap them, also when an assertion fails.
# - test_services: lockstep and start-up tests; they share the machine with unit tests but not with each other
#   (RESOURCE_LOCK).
# - test_services_rt: real-time tests and the loaded-machine test; each has the machine to itself (RUN_SERIAL):
#   what they judge (reallocation, rejoin, hang detection) must not depend on what else CI runs beside them.
foreach(target test_services test_services_rt)
  if(target STREQUAL "test_services")
    add_executable(${target} test_lockstep_equality.cpp)
    set(props RESOURCE_LOCK ev4wd_processes TIMEOUT 600 LABELS realtime)
  else()
    add_executable(${target} test_realtime.cpp test_wheel_safe_state.cpp test_wheel_kill.cpp test_lifecycle.cpp)
    set(props RUN_SERIAL TRUE TIMEOUT 900 LABELS realtime)
  endif()
  target_link_libraries(${target} PRIVATE GTest::gtest GTest::gtest_main ev4wd_runtime ev4wd_launch
                        nlohmann_json::nlohmann_json)
  ev4wd_target_defaults(${target})
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
  add_dependencies(${target} ev4wd-launch ev4wd-sim ev4wd-plant ev4wd-motion ev4wd-allocator ev4wd-wheel
                   ev4wd-recorder)
  target_compile_definitions(${target} PRIVATE
    EV4WD_BIN_DIR="$<TARGET_FILE_DIR:ev4wd-launch>"
    EV4WD_CYCLONEDDS_DIR="${PROJECT_SOURCE_DIR}/deploy/cyclonedds")
endforeach()

# The private domain's claim (process.hpp): no processes started.
ev4wd_add_gtest(test_private_domain test_private_domain.cpp)
target_link_libraries(test_private_domain PRIVATE ev4wd_launch nlohmann_json::nlohmann_json)
target_compile_definitions(test_private_domain PRIVATE EV4WD_BIN_DIR="$<TARGET_FILE_DIR:ev4wd-launch>"
                                                       EV4WD_CYCLONEDDS_DIR="${PROJECT_SOURCE_DIR}/deploy/cyclonedds")

# The services' DDS endpoint bundles (allocator, wheel process, recorder) matching one another in one process, and
# a command and a sample carried: no process started, a private domain.
ev4wd_add_gtest(test_endpoints LABEL process test_endpoints.cpp)
target_link_libraries(test_endpoints PRIVATE ev4wd_allocator ev4wd_wheelhost ev4wd_recorder ev4wd_launch)
target_compile_definitions(test_endpoints PRIVATE EV4WD_BIN_DIR="$<TARGET_FILE_DIR:ev4wd-launch>"
                                                  EV4WD_CYCLONEDDS_DIR="${PROJECT_SOURCE_DIR}/deploy/cyclonedds")
