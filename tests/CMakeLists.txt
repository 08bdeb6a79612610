# One line per test binary: quad_add_gtest(<name> SRC <files...> LIBS <targets...>
# [LABELS <labels...>] [RUN_SERIAL]).
# Labels: "unit" (in-process, no DDS), "process" (real executables as child processes).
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
  gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABELS}" RUN_SERIAL ${serial}
                       DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(unit)
add_subdirectory(process)
