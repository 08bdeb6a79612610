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

# System packages only (deploy/install_deps.sh installs them).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(spdlog REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)

# Warnings as errors for the project's own code only (applied per target, never to generated code).
function(quad_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion -Werror
                                           # GCC 12 reports false positives inside libstdc++
                                           # (std::regex, std::function) under sanitizers.
                                           $<$<CONFIG:Asan,Tsan>:-Wno-maybe-uninitialized>)
endfunction()

enable_testing()

add_subdirectory(common)
add_subdirectory(idl)
add_subdirectory(services)
# Benchmarks only mean something optimised: the sanitizer builds (Asan, Tsan, Fuzz) leave them
# out, which also shortens their builds in deploy/test.sh.
if(NOT CMAKE_BUILD_TYPE MATCHES "^(Asan|Tsan|Fuzz)$")
  add_subdirectory(bench)
endif()
add_subdirectory(tests)
