# The controller service: a DDS-free core (the control loop with the hot swap of the law), the
# quad_controller service around it, and the quadctl command-line client.
add_library(quad_control_loop STATIC control_loop.cc state_writers.cc answer_watches.cc)
quad_warnings(quad_control_loop)
target_include_directories(quad_control_loop PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(quad_control_loop PUBLIC quad_control quad_config quad_contract)

add_executable(quad_controller main.cc controller_node.cc)
quad_warnings(quad_controller)
target_link_libraries(quad_controller PRIVATE quad_control_loop quad_service_dds)

add_executable(quadctl quadctl.cc quadctl_commands.cc)
quad_warnings(quadctl)
target_link_libraries(quadctl PRIVATE quad_service_dds quad_config)
