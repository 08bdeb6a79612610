# What every service shares: the DDS participant wrapper (profiles, domain), SIGINT/SIGTERM
# handling, the command-line parser and logging set-up.
add_library(quad_service_common STATIC dds_node.cc every_nth_filter.cc realtime.cc shutdown.cc
                                       cli.cc)
quad_warnings(quad_service_common)
target_include_directories(quad_service_common PUBLIC ${PROJECT_SOURCE_DIR}/services)
target_compile_definitions(quad_service_common PRIVATE
  QUAD_DEFAULT_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/dds/quad_qos.xml")
target_link_libraries(quad_service_common PUBLIC quad_idl fastrtps fastcdr spdlog::spdlog
                                                 Threads::Threads)
