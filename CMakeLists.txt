cmake_minimum_required(VERSION 3.22)
project(quad_sdre VERSION 0.1.0 LANGUAGES CXX)

# Release (-O2) unless told otherwise: benchmarks and the experiment are only meaningful optimised.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(cmake/sanitizers.cmake)

# System packages (deploy/install_deps.sh installs them), and the patched Fast DDS below.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(spdlog REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)

# Fast DDS at run time: Debian's 2.9.1 rebuilt with deploy/fastdds_patches/ (a DDS-Security
# discovery race and an assertion abort fixed, session keys kept; docs/security.md, Patched Fast
# DDS), which deploy/install_deps.sh builds into /opt/quad-fastdds. The code compiles against
# Debian's headers (the same version); every binary gets a RUNPATH to the patched library, which
# has Debian's soname. -DQUAD_FASTDDS_PREFIX= (empty) keeps Debian's library.
set(QUAD_FASTDDS_PREFIX "/opt/quad-fastdds" CACHE PATH
    "Prefix of the patched libfastrtps (deploy/build_patched_fastdds.sh); empty: Debian's library")
set(QUAD_FASTDDS_LIB_DIR "")
if(QUAD_FASTDDS_PREFIX)
  set(stamp_file "${QUAD_FASTDDS_PREFIX}/lib/PATCHES")
  if(NOT EXISTS "${QUAD_FASTDDS_PREFIX}/lib/libfastrtps.so.2.9" OR NOT EXISTS "${stamp_file}")
    message(FATAL_ERROR "No patched Fast DDS in ${QUAD_FASTDDS_PREFIX}/lib (libfastrtps.so.2.9 "
                        "and PATCHES): run deploy/install_deps.sh, which builds it, or configure "
                        "with -DQUAD_FASTDDS_PREFIX= for Debian's library (which has the "
                        "DDS-Security discovery race of docs/security.md, Patched Fast DDS).")
  endif()
  execute_process(COMMAND bash ${PROJECT_SOURCE_DIR}/deploy/build_patched_fastdds.sh --stamp
                  OUTPUT_VARIABLE stamp_now RESULT_VARIABLE stamp_status)
  file(READ "${stamp_file}" stamp_built)
  if(NOT stamp_status EQUAL 0 OR NOT stamp_now STREQUAL stamp_built)
    message(FATAL_ERROR "${QUAD_FASTDDS_PREFIX}/lib holds a Fast DDS built from other patches or "
                        "another libfastrtps2.9 (${stamp_file}) than deploy/fastdds_patches/: run "
                        "deploy/install_deps.sh to build it again.")
  endif()
  set(QUAD_FASTDDS_LIB_DIR "${QUAD_FASTDDS_PREFIX}/lib")
  list(APPEND CMAKE_BUILD_RPATH "${QUAD_FASTDDS_LIB_DIR}")
  list(APPEND CMAKE_INSTALL_RPATH "${QUAD_FASTDDS_LIB_DIR}")
  message(STATUS "Fast DDS: the patched libfastrtps of ${QUAD_FASTDDS_LIB_DIR} (RUNPATH)")
else()
  message(WARNING "Fast DDS: Debian's unpatched libfastrtps (QUAD_FASTDDS_PREFIX is empty)")
endif()

# Warnings as errors for the project's own code only (applied per target, never to generated code).
function(quad_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion -Werror
                                           # GCC 12 reports false positives inside libstdc++
                                           # (std::regex, std::function) under sanitizers.
                                           $<$<CONFIG:Asan,Tsan>:-Wno-maybe-uninitialized>)
endfunction()

enable_testing()

# ThreadSanitizer builds: every executable loads tests/tsan/tsan_timed_locks.cc, which shows
# ThreadSanitizer the timed locks of the uninstrumented Fast DDS library.
if(CMAKE_BUILD_TYPE STREQUAL "Tsan")
  add_library(quad_tsan_timed_locks SHARED tests/tsan/tsan_timed_locks.cc)
  quad_warnings(quad_tsan_timed_locks)
  target_link_libraries(quad_tsan_timed_locks PRIVATE ${CMAKE_DL_LIBS})
  # Loaded although the linker sees no reference to it: libfastrtps binds to it at run time.
  link_libraries(-Wl,--no-as-needed quad_tsan_timed_locks)
endif()

add_subdirectory(common)
add_subdirectory(idl)
add_subdirectory(services)
# Benchmarks only mean something optimised: the sanitizer builds (Asan, Tsan, Fuzz) leave them
# out, which also shortens their builds in deploy/test.sh.
if(NOT CMAKE_BUILD_TYPE MATCHES "^(Asan|Tsan|Fuzz)$")
  add_subdirectory(bench)
endif()
add_subdirectory(tests)
