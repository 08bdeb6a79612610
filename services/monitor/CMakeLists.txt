# The monitor: a DDS-free aggregator (quad_monitor_core, unit-tested on synthetic records), the
# DDS service quad_monitor that records every sample into a run log and feeds the aggregator,
# and the offline reader quad_runlog (target quad_runlog_cli: the library that reads and writes
# run logs is already called quad_runlog) that replays a log into the same aggregator.
add_library(quad_monitor_core STATIC monitor_stats.cc counters.cc figures.cc reports.cc
            sequence_tracker.cc swap_tracker.cc)
quad_warnings(quad_monitor_core)
target_include_directories(quad_monitor_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(quad_monitor_core PUBLIC quad_stats quad_runlog quad_contract quad_service_runtime)

add_executable(quad_monitor main.cc monitor_node.cc recorder.cc)
quad_warnings(quad_monitor)
target_link_libraries(quad_monitor PRIVATE quad_monitor_core quad_service_dds quad_config)

add_executable(quad_runlog_cli runlog_main.cc)
set_target_properties(quad_runlog_cli PROPERTIES OUTPUT_NAME quad_runlog)
quad_warnings(quad_runlog_cli)
target_link_libraries(quad_runlog_cli PRIVATE quad_monitor_core quad_service_runtime quad_config)
