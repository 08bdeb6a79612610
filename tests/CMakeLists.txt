# One line per test binary: quad_add_gtest(<name> SRC <files...> LIBS <targets...>
# [LABELS <label>] [RUN_SERIAL]).
# Labels: "unit" (in-process, no DDS), "process" (real executables as child processes), "dds"
# (the whole system over real Fast DDS; serial).
include(GoogleTest)

# Every test runs with DDS-Security: the keystore of deploy/make_keystore.sh, made at build time
# in the build tree (never committed), is every test's $QUAD_DDS_KEYSTORE. Tests that need other
# credentials (expired, foreign, none) make their own.
set(QUAD_TEST_KEYSTORE ${PROJECT_BINARY_DIR}/test_keystore)
add_custom_command(
  OUTPUT ${QUAD_TEST_KEYSTORE}/governance.p7s
  COMMAND bash ${PROJECT_SOURCE_DIR}/deploy/make_keystore.sh --force ${QUAD_TEST_KEYSTORE}
  DEPENDS ${PROJECT_SOURCE_DIR}/deploy/make_keystore.sh
  COMMENT "DDS-Security keystore of the tests (deploy/make_keystore.sh)"
  VERBATIM)
add_custom_target(quad_test_keystore ALL DEPENDS ${QUAD_TEST_KEYSTORE}/governance.p7s)
set(QUAD_TEST_ENV "QUAD_DDS_KEYSTORE=${QUAD_TEST_KEYSTORE}")

function(quad_add_gtest name)
  cmake_parse_arguments(ARG "RUN_SERIAL" "" "SRC;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SRC})
  quad_warnings(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  set(serial FALSE)
  if(ARG_RUN_SERIAL)
    set(serial TRUE)
  endif()
  # One label per binary: gtest_discover_tests flattens a list value into separate property
  # arguments, which set_tests_properties then misreads.
  list(LENGTH ARG_LABELS label_count)
  if(label_count GREATER 1)
    message(FATAL_ERROR "quad_add_gtest(${name}): one label only, got ${ARG_LABELS}")
  endif()
  add_dependencies(${name} quad_test_keystore)
  gtest_discover_tests(${name} PROPERTIES RUN_SERIAL ${serial} LABELS ${ARG_LABELS}
                       ENVIRONMENT ${QUAD_TEST_ENV} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(tools)
# The Fuzz build type builds the libFuzzer targets only (deploy/fuzz.sh).
if(CMAKE_BUILD_TYPE STREQUAL "Fuzz")
  add_subdirectory(fuzz)
  return()
endif()
add_subdirectory(unit)
add_subdirectory(process)
add_subdirectory(plots)
