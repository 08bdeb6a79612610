# What every executable shares and that has no middleware in it: the command-line parser and
# start-up path, logging set-up, SIGINT/SIGTERM handling, clocks, deadline counting, rate-limited
# logging, real-time scheduling helpers, the CPU-use summary and the latency injection stage.
add_library(quad_service_runtime STATIC cli.cc realtime.cc shutdown.cc startup.cc
                                        summary.cc injection_stage.cc)
quad_warnings(quad_service_runtime)
target_include_directories(quad_service_runtime PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(quad_service_runtime PUBLIC quad_config quad_impair quad_stats spdlog::spdlog Threads::Threads)
