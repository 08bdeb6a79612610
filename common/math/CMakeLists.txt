add_library(quad_math care.cc)
target_include_directories(quad_math PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(quad_math PUBLIC Eigen3::Eigen)
quad_warnings(quad_math)
