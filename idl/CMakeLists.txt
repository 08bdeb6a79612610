# The topic contract. fastddsgen generates the C++ types and their PubSubTypes into the build
# tree at build time (${CMAKE_CURRENT_BINARY_DIR}/gen/idl/<name>.h, included as "idl/<name>.h");
# nothing generated is committed. The generated code is compiled without quad_warnings.
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(QUAD_IDL_FILES vehicle_state control_command controller_swap plant_report)
set(QUAD_IDL_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen/idl)
# fastddsgen refuses to run unless its -d directory exists.
file(MAKE_DIRECTORY ${QUAD_IDL_GEN_DIR})

set(QUAD_IDL_SOURCES)
foreach(name ${QUAD_IDL_FILES})
  set(outputs ${QUAD_IDL_GEN_DIR}/${name}.h ${QUAD_IDL_GEN_DIR}/${name}.cxx
              ${QUAD_IDL_GEN_DIR}/${name}PubSubTypes.h ${QUAD_IDL_GEN_DIR}/${name}PubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${FASTDDSGEN} -replace -d ${QUAD_IDL_GEN_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl
    COMMENT "fastddsgen ${name}.idl"
    VERBATIM)
  list(APPEND QUAD_IDL_SOURCES ${QUAD_IDL_GEN_DIR}/${name}.cxx
                               ${QUAD_IDL_GEN_DIR}/${name}PubSubTypes.cxx)
endforeach()

add_library(quad_idl STATIC ${QUAD_IDL_SOURCES})
# SYSTEM: the generated headers are included by code built with quad_warnings.
target_include_directories(quad_idl SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_link_libraries(quad_idl PUBLIC fastrtps fastcdr)
