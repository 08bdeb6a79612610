# Test tools: executables the process tests (and people) use to play a bad participant.
# quad_hostile: raw malformed samples on one topic (docs/testing.md, Test tools).
add_executable(quad_hostile quad_hostile.cc)
quad_warnings(quad_hostile)
target_link_libraries(quad_hostile PRIVATE quad_service_dds)
