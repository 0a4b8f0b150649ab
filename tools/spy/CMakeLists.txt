# ev4wd-spy: a passive observer of a live system (readers only), reports as text or JSON lines (docs/spy.md).
# The observer itself is a library so that the tests can exercise its decoding and step counting without DDS.
add_library(ev4wd_spy STATIC spy.cpp)
target_include_directories(ev4wd_spy PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ev4wd_spy PUBLIC ev4wd_service nlohmann_json::nlohmann_json)
ev4wd_target_defaults(ev4wd_spy)

add_executable(ev4wd-spy main.cpp)
target_link_libraries(ev4wd-spy PRIVATE ev4wd_spy)
target_compile_definitions(ev4wd-spy PRIVATE EV4WD_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy")
ev4wd_target_defaults(ev4wd-spy)
