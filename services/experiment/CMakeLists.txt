# The offline reproduction of the paper's section 5 (no middleware).
add_executable(sdre_experiment main.cc experiment_output.cc)
quad_warnings(sdre_experiment)
target_link_libraries(sdre_experiment PRIVATE quad_sim quad_control quad_config quad_service_runtime)

# The delay margin of both laws per weight set, theory and measured (docs/model_and_control.md).
add_executable(sdre_delay_margin delay_margin_main.cc experiment_output.cc)
quad_warnings(sdre_delay_margin)
target_link_libraries(sdre_delay_margin PRIVATE quad_sim quad_control quad_config
                      quad_service_runtime)
