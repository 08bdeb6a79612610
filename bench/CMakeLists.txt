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

# Per-sample cost of the latency injection draws and delay line (docs/benchmarks.md).
add_executable(injection_bench injection_bench.cc)
quad_warnings(injection_bench)
target_link_libraries(injection_bench PRIVATE quad_impair benchmark::benchmark)

# The offline delay sweep of issue 11: 3 weight sets x 2 laws x 50 delays x 5 s (docs/benchmarks.md).
add_executable(delay_sweep_bench delay_sweep_bench.cc)
quad_warnings(delay_sweep_bench)
target_link_libraries(delay_sweep_bench PRIVATE quad_sim quad_control benchmark::benchmark)

# OpenSSL 3's per-call cost of Fast DDS 2.9's session key derivation and AES-GCM decryption,
# against the same work with the algorithms fetched once (docs/benchmarks.md, DDS-Security cost).
find_package(OpenSSL REQUIRED)
add_executable(openssl_session_key_bench openssl_session_key_bench.cc)
quad_warnings(openssl_session_key_bench)
target_link_libraries(openssl_session_key_bench PRIVATE OpenSSL::Crypto benchmark::benchmark)

# How long a never-sleeping thread is not run, with the machine saturated (docs/benchmarks.md,
# Where the deadline misses come from).
add_executable(spin_gaps spin_gaps.cc)
quad_warnings(spin_gaps)
target_link_libraries(spin_gaps PRIVATE quad_service_runtime Threads::Threads)
