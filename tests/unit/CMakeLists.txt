quad_add_gtest(math_test SRC care_test.cc carex_test.cc lyapunov_test.cc pinv_test.cc LIBS quad_math)
quad_add_gtest(model_test SRC quadrotor_test.cc LIBS quad_model)
quad_add_gtest(control_test SRC sdre_test.cc altitude_test.cc closed_loop_test.cc
               LIBS quad_control quad_sim)
quad_add_gtest(histogram_test SRC histogram_test.cc LIBS quad_stats)
# Its own binary: it interposes malloc to count allocations, which sanitizers also do.
if(NOT CMAKE_BUILD_TYPE MATCHES "^(Asan|Tsan)$")
  quad_add_gtest(hot_path_alloc_test SRC hot_path_alloc_test.cc
                 LIBS quad_control quad_control_loop quad_plant_core)
endif()
include(config_tests.cmake)
quad_add_gtest(runlog_test SRC runlog_test.cc LIBS quad_runlog)
quad_add_gtest(system_config_test SRC system_config_test.cc LIBS quad_config)
target_compile_definitions(system_config_test PRIVATE QUAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
quad_add_gtest(control_loop_test SRC control_loop_test.cc LIBS quad_control_loop)
quad_add_gtest(plant_core_test SRC plant_core_test.cc LIBS quad_plant_core quad_sim quad_control)
quad_add_gtest(plant_parts_test SRC control_classifier_test.cc input_hold_test.cc
               loop_report_buffer_test.cc deadline_watch_test.cc LIBS quad_plant_core)
quad_add_gtest(monitor_stats_test SRC monitor_stats_test.cc LIBS quad_monitor_core)
quad_add_gtest(every_nth_filter_test SRC every_nth_filter_test.cc LIBS quad_service_dds)
quad_add_gtest(topics_test SRC topics_test.cc LIBS quad_service_dds LABELS dds)
quad_add_gtest(realtime_test SRC realtime_test.cc LIBS quad_service_runtime)
quad_add_gtest(deadline_counter_test SRC deadline_counter_test.cc LIBS quad_service_runtime)
quad_add_gtest(recent_requests_test SRC recent_requests_test.cc LIBS quad_control_loop)
