# One line per test binary: quad_add_gtest(<name> SRC <files...> LIBS <targets...>
# [LABELS <label>] [RUN_SERIAL]).
# Labels: "unit" (in-process, no DDS), "process" (real executables as child processes), "dds"
# (the whole system over real Fast DDS; serial).
include(GoogleTest)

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
  gtest_discover_tests(${name} PROPERTIES RUN_SERIAL ${serial} LABELS ${ARG_LABELS}
                       DISCOVERY_TIMEOUT 60)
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
