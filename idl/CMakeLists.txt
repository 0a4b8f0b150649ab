# The topic types: idlc generates C types and descriptors into the build tree.
idlc_generate(TARGET ev4wd_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/ev4wd.idl WARNINGS no-implicit-extensibility)
target_link_libraries(ev4wd_idl INTERFACE CycloneDDS::ddsc)
