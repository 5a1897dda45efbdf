cmake_minimum_required(VERSION 3.22)
project(granular VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: the engine is useless at -O0 and the tests run physics scenes.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(GRANULAR_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GRANULAR_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(GRANULAR_FUZZ "Build the libFuzzer targets of fuzz/ (clang; deploy/fuzz.sh)" OFF)
option(GRANULAR_NATIVE "Compile for this host's CPU (-march=native); results then differ across hosts" OFF)

# -ffp-contract=off: no fused multiply-add contraction, so a run gives bit-identical results
# on every x86-64 host that builds the same source (a run may resume on another worker).
set(GRANULAR_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
add_compile_options(-ffp-contract=off)
# The version workers and archives report (software_version).
add_compile_definitions(GRANULAR_VERSION="${PROJECT_VERSION}")
if(GRANULAR_NATIVE)
  add_compile_options(-march=native)
endif()
if(GRANULAR_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "GRANULAR_FUZZ needs clang (CXX=clang++): libFuzzer is clang's")
  endif()
  # Every library under the sanitizers, so a fault anywhere below a target is caught.
  add_compile_options(-fsanitize=address,undefined,fuzzer-no-link -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(CLI11 QUIET)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Protobuf REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(gRPC CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)

# The libraries from the bottom up; each folder links only what lies below it
# (docs/architecture.md).
add_subdirectory(geometry)
add_subdirectory(engine)
add_subdirectory(analysis)
add_subdirectory(picture)
add_subdirectory(protocol)
add_subdirectory(proto)
add_subdirectory(study)
add_subdirectory(report)
add_subdirectory(db)
add_subdirectory(archive)
add_subdirectory(vtk_export)
add_subdirectory(access)
add_subdirectory(http)
add_subdirectory(worker)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(dashboard)

if(GRANULAR_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(GRANULAR_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

if(GRANULAR_FUZZ)
  add_subdirectory(fuzz)
endif()
