# The IDL's names: none may be a C / POSIX macro or a C / C++ keyword, so that any vendor's generator compiles.
ev4wd_add_gtest(test_idl_names test_idl_names.cpp)
target_compile_definitions(test_idl_names PRIVATE EV4WD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Optional (skipped without fastddsgen and the Fast DDS headers): fastddsgen's C++ from our IDL compiles.
add_test(NAME idl_fastddsgen_cxx_compiles
         COMMAND ${CMAKE_COMMAND} -DIDL=${PROJECT_SOURCE_DIR}/idl/ev4wd.idl -DOUT=${CMAKE_CURRENT_BINARY_DIR}/fastddsgen
                 -DCXX=${CMAKE_CXX_COMPILER} -P ${CMAKE_CURRENT_SOURCE_DIR}/fastddsgen_test.cmake)
set_tests_properties(idl_fastddsgen_cxx_compiles PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED: " TIMEOUT 300 LABELS process)
