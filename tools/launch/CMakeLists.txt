# ev4wd-launch: starts the whole vehicle, runs one scenario, stops everything (deploy/ev4wd-up wraps it).
add_executable(ev4wd-launch main.cpp)
target_link_libraries(ev4wd-launch PRIVATE ev4wd_runtime ev4wd_alloc)  # ev4wd_alloc: the strategy is checked by name and options before anything starts
target_compile_definitions(ev4wd-launch PRIVATE EV4WD_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy")
ev4wd_target_defaults(ev4wd-launch)
