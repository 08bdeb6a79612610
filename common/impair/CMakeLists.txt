# Injected latency, jitter and loss (plain C++, no middleware): the seeded draws and the bounded
# delay line of the injection stage (services/runtime/injection_stage.h).
add_library(quad_impair impairment.cc)
target_include_directories(quad_impair PUBLIC ${PROJECT_SOURCE_DIR})
quad_warnings(quad_impair)
