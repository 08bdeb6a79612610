# The latency lab's real-time runs (services/lab/realtime): one case flown over DDS by the
# controller and plant binaries as child processes, and the real-time delay-margin bisection
# over it. quad_lab_realtime has no middleware in it (it runs the services); quadlab
# (services/lab) and sdre_realtime_margin use it.
add_library(quad_lab_realtime STATIC realtime_run.cc realtime_margin.cc child_process.cc)
quad_warnings(quad_lab_realtime)
target_include_directories(quad_lab_realtime PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(quad_lab_realtime PUBLIC quad_config quad_sim quad_model Eigen3::Eigen
                      protobuf::libprotobuf)

# The real-time delay margin of one law and weight set (docs/model_and_control.md, Delay margin).
add_executable(sdre_realtime_margin realtime_margin_main.cc)
quad_warnings(sdre_realtime_margin)
target_link_libraries(sdre_realtime_margin PRIVATE quad_lab_realtime quad_service_runtime)
