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

# The IDL contract hash (docs/architecture.md, IDL contract): SHA-256 over the topic IDL files,
# sorted by path, each as "<name>\n<contents>\n"; its first 16 hex digits go into the generated
# header idl/contract_version.h (kIdlContractHash) in the build tree. Editing an IDL file
# re-runs CMake, so the hash follows the files. quad_idl_contract_hash() is also used by tests
# that build a deliberately different contract (tests/data/skew).
function(quad_idl_contract_hash out_var)
  set(files ${ARGN})
  list(SORT files)
  set(text "")
  foreach(f ${files})
    get_filename_component(fname ${f} NAME)
    file(READ ${f} contents)
    string(APPEND text "${fname}\n${contents}\n")
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${f})
  endforeach()
  string(SHA256 full "${text}")
  string(SUBSTRING "${full}" 0 16 short)
  set(${out_var} ${short} PARENT_SCOPE)
endfunction()

set(QUAD_IDL_PATHS)
foreach(name ${QUAD_IDL_FILES})
  list(APPEND QUAD_IDL_PATHS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl)
endforeach()
quad_idl_contract_hash(QUAD_IDL_CONTRACT_HASH ${QUAD_IDL_PATHS})
set(QUAD_IDL_CONTRACT_HASH ${QUAD_IDL_CONTRACT_HASH} PARENT_SCOPE)
set(QUAD_IDL_PATHS ${QUAD_IDL_PATHS} PARENT_SCOPE)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/contract_version.h.in ${QUAD_IDL_GEN_DIR}/contract_version.h
               @ONLY)
message(STATUS "IDL contract hash ${QUAD_IDL_CONTRACT_HASH}")
