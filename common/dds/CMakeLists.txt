# DDS layer: RAII owners of Cyclone DDS handles, typed write/take, the QoS table, writer liveliness, staleness.
#
# ev4wd_idl is an INTERFACE library whose *sources* (the idlc output) compile in whoever links it. We compile
# them once, into ev4wd_idl_c (PRIVATE link, so they do not propagate further), without our C++ warning flags
# (generated C code), and re-export its include directory and ddsc. Link ev4wd_dds (or ev4wd_idl_c) rather
# than ev4wd_idl directly, or the generated code is compiled twice.
add_library(ev4wd_idl_c STATIC)
target_link_libraries(ev4wd_idl_c PRIVATE ev4wd_idl PUBLIC CycloneDDS::ddsc)
target_include_directories(ev4wd_idl_c PUBLIC $<TARGET_PROPERTY:ev4wd_idl,INTERFACE_INCLUDE_DIRECTORIES>)

add_library(ev4wd_dds STATIC
  error.cpp
  log_sink.cpp
  qos.cpp
  roudi.cpp
  security.cpp
  thread_config.cpp
  transport.cpp
  wheel_writers.cpp
  writer_monitor.cpp
)
target_include_directories(ev4wd_dds PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_dds PUBLIC ev4wd_idl_c CycloneDDS::ddsc spdlog::spdlog Threads::Threads PRIVATE pugixml::pugixml)
ev4wd_target_defaults(ev4wd_dds)

# Cyclone's DDS Security plugins (loaded at run time by path): Debian ships them in libddsc0debian's own folder.
find_path(EV4WD_DDS_SECURITY_LIB_DIR libdds_security_auth.so
  PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE} /usr/lib
        /usr/local/lib
  NO_DEFAULT_PATH)
if(NOT EV4WD_DDS_SECURITY_LIB_DIR)
  message(FATAL_ERROR "Cyclone DDS security plugins (libdds_security_auth.so) not found: Debian package "
                      "libddsc0debian")
endif()
target_compile_definitions(ev4wd_dds PRIVATE EV4WD_DDS_SECURITY_LIB_DIR="${EV4WD_DDS_SECURITY_LIB_DIR}")
