# Every direct subfolder of DIR that has a CMakeLists.txt is one area: added in name order.
# Areas link to each other's targets by name (CMake resolves them after all are defined).
function(ev4wd_add_areas dir)
  file(GLOB children RELATIVE ${dir} ${dir}/*)
  list(SORT children)
  foreach(child ${children})
    if(IS_DIRECTORY ${dir}/${child} AND EXISTS ${dir}/${child}/CMakeLists.txt)
      add_subdirectory(${child})
    endif()
  endforeach()
endfunction()
