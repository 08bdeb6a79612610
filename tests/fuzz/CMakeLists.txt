# libFuzzer targets (build type Fuzz, clang only: deploy/fuzz.sh). Each target is also a ctest
# test (label fuzz) that runs a bounded number of iterations from its committed seed corpus
# (corpus/<name>/), with a fixed seed, so the suite is reproducible; deploy/fuzz.sh runs them
# longer. New inputs go to a temporary directory, never into the committed corpus.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "build type Fuzz needs clang (CXX=clang++-14): libFuzzer is clang's")
endif()

set(QUAD_FUZZ_RUNS 20000 CACHE STRING "Iterations per fuzz target in the test suite")
add_custom_target(quad_fuzzers)

# quad_add_fuzzer(<name> SRC <files...> LIBS <targets...> [RUNS <n>])
function(quad_add_fuzzer name)
  cmake_parse_arguments(ARG "" "RUNS" "SRC;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SRC})
  quad_warnings(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(quad_fuzzers ${name})
  if(NOT ARG_RUNS)
    set(ARG_RUNS ${QUAD_FUZZ_RUNS})
  endif()
  add_test(NAME fuzz.${name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:${name}>
                   ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${ARG_RUNS})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT 600)
endfunction()

quad_add_fuzzer(fuzz_system_config SRC fuzz_system_config.cc LIBS quad_config)
quad_add_fuzzer(fuzz_experiment_config SRC fuzz_experiment_config.cc LIBS quad_config)
quad_add_fuzzer(fuzz_campaign_config SRC fuzz_campaign_config.cc LIBS quad_config)
quad_add_fuzzer(fuzz_runlog_reader SRC fuzz_runlog_reader.cc LIBS quad_runlog RUNS 10000)
quad_add_fuzzer(fuzz_swap_request SRC fuzz_swap_request.cc LIBS quad_control_loop quad_config
                RUNS 2000)
quad_add_fuzzer(fuzz_topic_types SRC fuzz_topic_types.cc LIBS quad_service_dds RUNS 200000)

# Writes the seed corpora of the targets above (run once by hand, output committed):
#   build-fuzz/tests/fuzz/fuzz_make_seeds tests/fuzz/corpus
add_executable(fuzz_make_seeds make_seeds.cc)
quad_warnings(fuzz_make_seeds)
target_link_libraries(fuzz_make_seeds PRIVATE quad_runlog quad_service_dds)
add_dependencies(quad_fuzzers fuzz_make_seeds)
