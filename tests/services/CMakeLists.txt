# Integration tests of the distributed system: they start the real service processes (through the launcher or
# one by one) on a private domain id and always reap them, also when an assertion fails.
ev4wd_add_gtest(test_services test_lockstep_equality.cpp test_realtime.cpp test_wheel_safe_state.cpp
                 test_wheel_kill.cpp)
target_link_libraries(test_services PRIVATE ev4wd_service nlohmann_json::nlohmann_json)
add_dependencies(test_services ev4wd-launch ev4wd-sim ev4wd-plant ev4wd-motion ev4wd-allocator ev4wd-wheel
                 ev4wd-recorder)
target_compile_definitions(test_services PRIVATE
  EV4WD_BIN_DIR="$<TARGET_FILE_DIR:ev4wd-launch>"
  EV4WD_CYCLONEDDS_DIR="${PROJECT_SOURCE_DIR}/deploy/cyclonedds")
