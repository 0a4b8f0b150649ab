# ev4wd-spy: a passive observer of a live domain (readers only), one file per subcommand (cmd_*.cpp) over a shared
# core (docs/spy.md). The core is a library so that the tests can exercise its decoding and counting without DDS.
add_library(ev4wd_spy STATIC
  spy.cpp         # top's observer of an ev4wd system
  names.cpp       # the groups, the names of bits, states and modes; step streams
  render.cpp      # the text of a report
  cli.cpp         # common options, session
  discovery.cpp   # built-in topics: participants, writers, readers
  qos_view.cpp    # QoS summaries, request-versus-offer check
  xtypes.cpp      # type trees from TypeObjects
  cdr_decoder.cpp # serialized samples over a type tree into JSON
  any_reader.cpp  # a reader of any topic (type lookup, serialized samples)
  raw_type.cpp    # a reader type for writers without type information
  rate.cpp        # hz / bw
  idl_text.cpp    # type trees as IDL text (record's omgidl schemas)
  mcap_file.cpp   # record's MCAP file (third_party/mcap)
  mcap_info.cpp   # info: an MCAP file's structure and summary
)
target_include_directories(ev4wd_spy PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ev4wd_spy PUBLIC ev4wd_runtime nlohmann_json::nlohmann_json CLI11::CLI11 ev4wd::mcap)
target_compile_definitions(ev4wd_spy PRIVATE EV4WD_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy")
ev4wd_target_defaults(ev4wd_spy)

add_executable(ev4wd-spy main.cpp cmd_top.cpp cmd_ps.cpp cmd_ls.cpp cmd_events.cpp cmd_echo.cpp cmd_hz.cpp cmd_bw.cpp
                         cmd_record.cpp cmd_info.cpp cmd_replay.cpp)
target_link_libraries(ev4wd-spy PRIVATE ev4wd_spy)
ev4wd_target_defaults(ev4wd-spy)
