# Latency statistics (plain C++, no middleware): fixed-memory log-linear histogram; the offset
# between two hosts' clocks from the four timestamps of each control cycle.
add_library(quad_stats histogram.cc clock_offset.cc)
target_include_directories(quad_stats PUBLIC ${PROJECT_SOURCE_DIR})
quad_warnings(quad_stats)
