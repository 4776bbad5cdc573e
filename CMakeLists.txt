cmake_minimum_required(VERSION 3.25)
project(Obscura VERSION 0.1 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

option(OBSCURA_NATIVE "Build for -march=native (benchmarking only; results may differ in the last bits from the x86-64-v3 baseline)" OFF)
option(OBSCURA_BUILD_TESTS "Build the GoogleTest suite" ON)
option(OBSCURA_BUILD_BENCH "Build the Google Benchmark suite" ON)
option(OBSCURA_VECTORIZE_REPORT "Print GCC's vectorization report for the hot loops" OFF)
option(OBSCURA_FUZZ "Build the libFuzzer target (needs clang)" OFF)
option(OBSCURA_BUILD_PYTHON "Build the obscura Python module (python/) when pybind11, Python 3 and NumPy are found" ON)
# The Python module links the static libraries into a shared object, so they are position
# independent (the outputs stay bit-identical: PIC changes addressing, not arithmetic).
if(OBSCURA_BUILD_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

include(cmake/Dependencies.cmake)

# Flags live on an interface target that every Obscura target links, not in global variables.
# -ffp-contract=off: FMA only where written out, so one source gives the same bits on any
# x86-64-v3 machine; no -ffast-math, so no approximate rcp/rsqrt either.
add_library(obscura_flags INTERFACE)
add_library(obscura::flags ALIAS obscura_flags)
if(OBSCURA_NATIVE)
  target_compile_options(obscura_flags INTERFACE -march=native)
else()
  target_compile_options(obscura_flags INTERFACE -march=x86-64-v3)
endif()
target_compile_options(obscura_flags INTERFACE -ffp-contract=off -fno-math-errno -Wall -Wextra -Wno-unused-parameter)
# The fuzzing build (the asan-clang preset, build-asan-clang: `make asan-clang`, `make fuzz`):
# coverage instrumentation for libFuzzer and ASan + UBSan, float-cast-overflow and
# float-divide-by-zero included, on every target; tests/fuzz links libFuzzer's main into the
# fuzz_* targets. The test suite runs in the same build (the coverage callbacks are no-ops there).
if(OBSCURA_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "OBSCURA_FUZZ needs clang (libFuzzer): configure with CXX=clang++ (cmake --preset asan-clang)")
  endif()
  set(OBSCURA_SANITIZERS address,undefined,float-cast-overflow,float-divide-by-zero)
  target_compile_options(obscura_flags INTERFACE -fsanitize=fuzzer-no-link,${OBSCURA_SANITIZERS} -fno-omit-frame-pointer
                         -fno-sanitize-recover=all)
  target_link_options(obscura_flags INTERFACE -fsanitize=${OBSCURA_SANITIZERS})
endif()
if(OBSCURA_VECTORIZE_REPORT AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(obscura_flags INTERFACE -fopt-info-vec-optimized)
endif()

# One library per stage of a frame; dependencies point one way (the whole link graph is drawn in
# ARCHITECTURE.md and checked against CMake's by the architecture.dependencies test):
# core <- scene <- rasterizer <- gbuffer <- {ssao, shading} <- frame <- apps, reference beside ssao,
# voxel (scene, rasterizer) beside gbuffer.
add_subdirectory(core)
add_subdirectory(scene)
add_subdirectory(rasterizer)
add_subdirectory(voxel)
add_subdirectory(gbuffer)
add_subdirectory(ssao)
add_subdirectory(reference)
add_subdirectory(shading)
add_subdirectory(frame)
add_subdirectory(inspect)
add_subdirectory(study)
add_subdirectory(profile)
add_subdirectory(report)
add_subdirectory(apps)

if(OBSCURA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(OBSCURA_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(OBSCURA_BUILD_PYTHON)
  add_subdirectory(python)  # skips itself when pybind11, Python 3 or NumPy is missing
endif()
if(OBSCURA_FUZZ OR OBSCURA_BUILD_TESTS)
  add_subdirectory(tests/fuzz)  # libFuzzer targets (OBSCURA_FUZZ), and ctests replaying their corpus and regressions
endif()
