# Tests, one subfolder per room they test (tests/X for common/X; tests/services, tests/tools, tests/install for the
# processes, tools and installed tree). Every test carries one ctest label, so that the fast ones run alone:
#   unit      pure test binaries and checks, no process started, no timing judged (ctest -L unit: about a minute);
#   process   tests that start the programs (the simulator, the tools, the services) and share the machine;
#   realtime  tests that need the machine to themselves or a lock on it (RUN_SERIAL, RESOURCE_LOCK): real time;
#   install   the installed tree and the package (tests/install).
# ctest without -L runs them all.

# ev4wd_add_gtest(name [LABEL unit|process|realtime] [PROPERTIES prop value ...] sources...): a gtest binary whose
# tests ctest discovers, labelled `unit` unless told otherwise.
function(ev4wd_add_gtest name)
  cmake_parse_arguments(arg "" "LABEL" "PROPERTIES" ${ARGN})
  if(NOT arg_LABEL)
    set(arg_LABEL unit)
  endif()
  add_executable(${name} ${arg_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main)
  ev4wd_target_defaults(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS ${arg_LABEL} ${arg_PROPERTIES})
endfunction()

# ev4wd_label_discovered(target label...): more than one label for the tests gtest_discover_tests found in `target`
# (its PROPERTIES cannot carry a list), set when ctest reads the folder, after the discovered tests.
function(ev4wd_label_discovered target)
  set(file ${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake)
  file(WRITE ${file} "if(${target}_TESTS)\n  set_tests_properties(\${${target}_TESTS} PROPERTIES LABELS \"${ARGN}\")\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${file})
endfunction()

ev4wd_add_areas(${CMAKE_CURRENT_SOURCE_DIR})

# The install tests (tests/install, plain add_test()s): labelled by their folder, the folder left as it is.
set_property(DIRECTORY install PROPERTY LABELS install)
