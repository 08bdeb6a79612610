# quad_plant: the quadrotor simulation as a DDS service.
# quad_plant_core: the cycle logic (model, control classification, zero-order hold, failsafe,
# loop samples, deadline watch, trajectory CSV) with no middleware in it, unit-tested in
# tests/unit/plant_core_test.cc and tests/unit/plant_parts_test (one test file per part).
add_library(quad_plant_core STATIC plant_core.cc control_classifier.cc input_hold.cc
            loop_report_buffer.cc deadline_watch.cc trajectory_writer.cc)
quad_warnings(quad_plant_core)
target_include_directories(quad_plant_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(quad_plant_core PUBLIC quad_model quad_stats quad_contract Eigen3::Eigen
                      Threads::Threads)

add_executable(quad_plant main.cc plant_node.cc plant_runner.cc plant_setup.cc)
quad_warnings(quad_plant)
target_link_libraries(quad_plant PRIVATE quad_plant_core quad_service_dds quad_config)
