# The DDS glue every service shares: the participant wrapper (profiles, domain, DDS-Security,
# vehicle partition), the topic contract and the writer-side every-N-th-cycle content filter.
# DDS-Security (keystore layout, its check with OpenSSL, the plugin properties): its own library,
# so that a test tool of another IDL contract (tests/tools/quad_skew_publisher) can use it.
find_package(OpenSSL REQUIRED)
add_library(quad_dds_security STATIC security.cc)
quad_warnings(quad_dds_security)
target_include_directories(quad_dds_security PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(quad_dds_security PUBLIC fastrtps fastcdr OpenSSL::Crypto)

add_library(quad_service_dds STATIC dds_node.cc every_nth_filter.cc guarded_type.cc
            control_writers.cc in_command.cc log_consumer.cc participant_admission.cc
            pending_authentications.cc)
quad_warnings(quad_service_dds)
target_include_directories(quad_service_dds PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(quad_service_dds PRIVATE
  QUAD_DEFAULT_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/dds/quad_qos.xml")
target_link_libraries(quad_service_dds PUBLIC quad_service_runtime quad_contract quad_idl quad_runlog
                                              quad_dds_security fastrtps fastcdr)
