# Typed configuration: experiment.proto (the offline experiment), system.proto (the DDS
# services, which imports experiment.proto) and campaign.proto (quadlab's latency campaigns,
# which imports both), all protobuf text format, and their loaders.
#
# The C++ code of the .proto files is generated at build time into the build tree
# (${CMAKE_CURRENT_BINARY_DIR}/gen/common/config/<name>.pb.{h,cc}, included as "common/config/<name>.pb.h"),
# never into the source tree. It is compiled in its own target, quad_config_proto, without
# quad_warnings: generated code must not get -Werror.

set(QUAD_CONFIG_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
# protoc does not create its output directory.
file(MAKE_DIRECTORY ${QUAD_CONFIG_GEN_DIR}/common/config)

add_library(quad_config_proto STATIC experiment.proto system.proto campaign.proto)
# FindProtobuf's protobuf_generate (CMake >= 3.13; Debian's protobuf 3.21 ships no CMake package
# config, so this is the module version): runs protoc with -I ${CMAKE_CURRENT_SOURCE_DIR}, which
# places the outputs directly in PROTOC_OUT_DIR. system.proto's `import "experiment.proto"` thus
# becomes `#include "experiment.pb.h"` in system.pb.h, found next to it in gen/common/config.
protobuf_generate(TARGET quad_config_proto LANGUAGE cpp
                  PROTOC_OUT_DIR ${QUAD_CONFIG_GEN_DIR}/common/config)
# protobuf_generate makes each output depend on its own .proto only; regenerate system.pb.* when
# the imported file changes too.
add_custom_command(OUTPUT ${QUAD_CONFIG_GEN_DIR}/common/config/system.pb.h APPEND
                   DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/experiment.proto)
add_custom_command(OUTPUT ${QUAD_CONFIG_GEN_DIR}/common/config/campaign.pb.h APPEND
                   DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/experiment.proto
                           ${CMAKE_CURRENT_SOURCE_DIR}/system.proto)
# SYSTEM: the generated headers are included by code built with quad_warnings.
target_include_directories(quad_config_proto SYSTEM PUBLIC ${QUAD_CONFIG_GEN_DIR})
target_link_libraries(quad_config_proto PUBLIC protobuf::libprotobuf)

# validation.{h,cc}: range checks and conversions shared by both loaders (internal).
add_library(quad_config STATIC experiment_config.cc system_config.cc campaign_config.cc
            validation.cc)
quad_warnings(quad_config)
target_include_directories(quad_config PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(quad_config PUBLIC quad_config_proto quad_impair quad_model Eigen3::Eigen protobuf::libprotobuf)
