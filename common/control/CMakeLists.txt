add_library(quad_control controller.cc altitude.cc diagnostics.cc sdre.cc sampled_loop.cc delay_margin.cc)
target_include_directories(quad_control PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(quad_control PUBLIC quad_model quad_math Eigen3::Eigen)
quad_warnings(quad_control)
