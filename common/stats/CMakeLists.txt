# Latency statistics (plain C++, no middleware): fixed-memory log-linear histogram.
add_library(quad_stats histogram.cc)
target_include_directories(quad_stats PUBLIC ${PROJECT_SOURCE_DIR})
quad_warnings(quad_stats)
