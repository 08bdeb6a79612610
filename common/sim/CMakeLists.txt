add_library(quad_sim closed_loop.cc delay_margin.cc)
target_include_directories(quad_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(quad_sim PUBLIC quad_control quad_model Eigen3::Eigen)
quad_warnings(quad_sim)
