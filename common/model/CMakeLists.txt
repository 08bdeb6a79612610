add_library(quad_model quadrotor.cc attitude_sdc.cc state_envelope.cc)
target_include_directories(quad_model PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(quad_model PUBLIC Eigen3::Eigen)
quad_warnings(quad_model)
