# ev4wd-chaos: fault campaigns against the live system and their report (docs/faults.md). The campaign parser and
# the report are a library so that the tests can check them without processes.
add_library(ev4wd_chaos STATIC
  campaign.cpp        # the campaign file, its faults expanded
  run.cpp             # run: the system started, the faults sent, the fault log
  report.cpp          # report: the three parts below, composed
  report_records.cpp  #   the campaign's and the run's records read
  report_metrics.cpp  #   each fault judged, the campaign's totals
  report_render.cpp   #   markdown and gnuplot
)
target_include_directories(ev4wd_chaos PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ev4wd_chaos PUBLIC ev4wd_runtime nlohmann_json::nlohmann_json PRIVATE yaml-cpp)
ev4wd_target_defaults(ev4wd_chaos)

add_executable(ev4wd-chaos main.cpp)
target_link_libraries(ev4wd-chaos PRIVATE ev4wd_chaos)
ev4wd_target_defaults(ev4wd-chaos)
target_compile_definitions(ev4wd_chaos PRIVATE EV4WD_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy")
