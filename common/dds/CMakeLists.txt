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
  writer_monitor.cpp
)
target_include_directories(ev4wd_dds PUBLIC ${EV4WD_COMMON_DIR})
target_link_libraries(ev4wd_dds PUBLIC ev4wd_idl_c CycloneDDS::ddsc spdlog::spdlog Threads::Threads)
ev4wd_target_defaults(ev4wd_dds)
