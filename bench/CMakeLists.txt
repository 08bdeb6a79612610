add_executable(sdre_bench sdre_bench.cc)
quad_warnings(sdre_bench)
# SLICOT (Debian libslicot-dev) is the reference solver the benchmark compares against; it is
# linked here only, never into the library.
find_library(SLICOT_LIBRARY slicot REQUIRED)
target_link_libraries(sdre_bench PRIVATE quad_control quad_model quad_math benchmark::benchmark
                      ${SLICOT_LIBRARY})
target_compile_definitions(sdre_bench PRIVATE QUAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The machine's wake-up lateness floor under the plant's loop (deploy/bench_latency.sh prints it).
add_executable(wakeup_latency wakeup_latency.cc)
quad_warnings(wakeup_latency)
target_link_libraries(wakeup_latency PRIVATE quad_service_runtime)

# Samples of many vehicle ids for the monitor's memory figure (bench/monitor_memory.sh).
add_executable(fake_vehicles fake_vehicles.cc)
quad_warnings(fake_vehicles)
target_link_libraries(fake_vehicles PRIVATE quad_service_dds)
