# The latency lab: quadlab runs a campaign (common/config/campaign.proto). quad_lab holds the
# pure logic (case expansion, criteria, table/CSV/JUnit formatting), the offline runner and the
# real-time cases' configs, with no middleware (the real-time runs spawn the services through
# quad_lab_realtime, services/lab/realtime); docs/latency_lab.md.
add_library(quad_lab STATIC campaign.cc offline_runner.cc realtime_cases.cc)
quad_warnings(quad_lab)
target_include_directories(quad_lab PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(quad_lab PUBLIC quad_lab_realtime quad_config quad_sim quad_control quad_model
                      Eigen3::Eigen protobuf::libprotobuf)

add_executable(quadlab quadlab_main.cc)
quad_warnings(quadlab)
target_link_libraries(quadlab PRIVATE quad_lab quad_service_runtime)
