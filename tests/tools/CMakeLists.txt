# Command-line tools run as a user would.
add_test(NAME ev4wd_effmap_writes_physical_maps
         COMMAND ${CMAKE_COMMAND} -DEFFMAP=$<TARGET_FILE:ev4wd-effmap> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/effmap
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/effmap_test.cmake)
set_tests_properties(ev4wd_effmap_writes_physical_maps PROPERTIES LABELS process)

# ev4wd-spy: its decoding and counting, and the tool beside real runs started by the launcher (process helpers of
# tests/services).
ev4wd_add_gtest(test_spy LABEL process test_spy.cpp)
target_link_libraries(test_spy PRIVATE ev4wd_spy nlohmann_json::nlohmann_json)
target_include_directories(test_spy PRIVATE ${PROJECT_SOURCE_DIR}/tests/services)
# A foreign participant in plain Cyclone C with a type of its own (probe/probe.idl, compiled by idlc here), for the
# spy's ps / ls / echo / events tests.
idlc_generate(TARGET ev4wd_test_probe_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/probe/probe.idl WARNINGS no-implicit-extensibility)
add_executable(ev4wd-test-probe probe/probe.c)
target_link_libraries(ev4wd-test-probe PRIVATE ev4wd_test_probe_idl CycloneDDS::ddsc)
target_compile_options(ev4wd-test-probe PRIVATE -Wall -Wextra -Werror)
add_dependencies(test_spy ev4wd-test-probe)
target_compile_definitions(test_spy PRIVATE EV4WD_PROBE="$<TARGET_FILE:ev4wd-test-probe>")
add_dependencies(test_spy ev4wd-spy ev4wd-launch ev4wd-plant ev4wd-motion ev4wd-allocator ev4wd-wheel ev4wd-recorder)
target_compile_definitions(test_spy PRIVATE
  EV4WD_BIN_DIR="$<TARGET_FILE_DIR:ev4wd-launch>"
  EV4WD_CYCLONEDDS_DIR="${PROJECT_SOURCE_DIR}/deploy/cyclonedds")

# ev4wd-spy record / info against real readers: Foxglove's MCAP and IDL libraries for Node (mcap-reader/, pinned by
# its package-lock.json), installed into the build by the fixture test below; the probe and the launcher's runs
# as above. No timing assertions; private domain; processes killed by PID.
find_program(EV4WD_NODE node)
add_test(NAME SpyMcap.ReaderInstalled
         COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/mcap-reader
                 -DDEST=${CMAKE_CURRENT_BINARY_DIR}/mcap-reader -P ${CMAKE_CURRENT_SOURCE_DIR}/mcap-reader/install.cmake)
set_tests_properties(SpyMcap.ReaderInstalled PROPERTIES FIXTURES_SETUP mcap_reader LABELS "mcap;process" TIMEOUT 600
                     SKIP_REGULAR_EXPRESSION "ev4wd-skip:")
add_executable(test_mcap test_mcap.cpp)
target_link_libraries(test_mcap PRIVATE ev4wd_spy nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_include_directories(test_mcap PRIVATE ${PROJECT_SOURCE_DIR}/tests/services)
ev4wd_target_defaults(test_mcap)
add_dependencies(test_mcap ev4wd-test-probe ev4wd-spy ev4wd-launch ev4wd-plant ev4wd-motion ev4wd-allocator
                 ev4wd-wheel ev4wd-recorder)
target_compile_definitions(test_mcap PRIVATE
  EV4WD_PROBE="$<TARGET_FILE:ev4wd-test-probe>"
  EV4WD_BIN_DIR="$<TARGET_FILE_DIR:ev4wd-launch>"
  EV4WD_CYCLONEDDS_DIR="${PROJECT_SOURCE_DIR}/deploy/cyclonedds"
  EV4WD_NODE="${EV4WD_NODE}"
  EV4WD_MCAP_READER="${CMAKE_CURRENT_BINARY_DIR}/mcap-reader/read.js"
  EV4WD_MCAP_READER_UNREACHABLE="${CMAKE_CURRENT_BINARY_DIR}/mcap-reader/UNREACHABLE")
gtest_discover_tests(test_mcap DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 600 FIXTURES_REQUIRED mcap_reader)
ev4wd_label_discovered(test_mcap mcap process)
