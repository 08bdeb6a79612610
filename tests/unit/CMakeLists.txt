quad_add_gtest(math_test SRC care_test.cc carex_test.cc lyapunov_test.cc pinv_test.cc LIBS quad_math)
quad_add_gtest(model_test SRC quadrotor_test.cc LIBS quad_model)
quad_add_gtest(control_test SRC sdre_test.cc altitude_test.cc closed_loop_test.cc
               LIBS quad_control quad_sim)
quad_add_gtest(histogram_test SRC histogram_test.cc LIBS quad_stats)
# Its own binary: it interposes malloc to count allocations, which sanitizers also do.
if(NOT CMAKE_BUILD_TYPE MATCHES "^(Asan|Tsan)$")
  quad_add_gtest(hot_path_alloc_test SRC hot_path_alloc_test.cc LIBS quad_control)
endif()
include(config_tests.cmake)
quad_add_gtest(runlog_test SRC runlog_test.cc LIBS quad_runlog)
quad_add_gtest(system_config_test SRC system_config_test.cc LIBS quad_config)
target_compile_definitions(system_config_test PRIVATE QUAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
