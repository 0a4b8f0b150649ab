# Command-line tools run as a user would.
add_test(NAME ev4wd_effmap_writes_physical_maps
         COMMAND ${CMAKE_COMMAND} -DEFFMAP=$<TARGET_FILE:ev4wd-effmap> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/effmap
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/effmap_test.cmake)
