# The monitor's durable run log: runlog.proto (length-delimited Record messages) and its
# crash-tolerant writer and reader.
#
# As in common/config: the C++ code of runlog.proto is generated at build time into
# ${CMAKE_CURRENT_BINARY_DIR}/gen/common/runlog/runlog.pb.{h,cc} (included as "common/runlog/runlog.pb.h"),
# never into the source tree, and compiled in its own target, quad_runlog_proto, without
# quad_warnings: generated code must not get -Werror.

set(QUAD_RUNLOG_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
# protoc does not create its output directory.
file(MAKE_DIRECTORY ${QUAD_RUNLOG_GEN_DIR}/common/runlog)

add_library(quad_runlog_proto STATIC runlog.proto)
# FindProtobuf's protobuf_generate runs protoc with -I ${CMAKE_CURRENT_SOURCE_DIR}, which places
# the outputs directly in PROTOC_OUT_DIR.
protobuf_generate(TARGET quad_runlog_proto LANGUAGE cpp
                  PROTOC_OUT_DIR ${QUAD_RUNLOG_GEN_DIR}/common/runlog)
# SYSTEM: the generated header is included by code built with quad_warnings.
target_include_directories(quad_runlog_proto SYSTEM PUBLIC ${QUAD_RUNLOG_GEN_DIR})
target_link_libraries(quad_runlog_proto PUBLIC protobuf::libprotobuf)

add_library(quad_runlog STATIC run_log.cc)
quad_warnings(quad_runlog)
target_include_directories(quad_runlog PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(quad_runlog PUBLIC quad_runlog_proto protobuf::libprotobuf)
