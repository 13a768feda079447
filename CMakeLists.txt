cmake_minimum_required(VERSION 3.25)
project(lfm VERSION 0.1.0 LANGUAGES CXX)

# lfm: a reference implementation of Light Field Mapping (Chen et al., SIGGRAPH 2002)
# and an exact multi-pass rasterizer. Layout: raster/ (library lfm::raster, the bottom layer),
# ref/ (library lfm::ref, grouped by pipeline phase; ref/gl/ the OpenGL harness, ref/bench/
# the benchmark workloads, ref/cli/ the `lfm` program), tests/ (doctest tests only).

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
include(GNUInstallDirs)

# Determinism: IEEE float semantics everywhere. No -ffast-math, no FMA contraction (a fused
# multiply-add rounds once where the reference model rounds twice), no -march=native in the
# default build. LFM_NATIVE=ON gives a separate native build for benchmarks only.
option(LFM_NATIVE "Build with -march=native (benchmarks only; not portable)" OFF)
option(LFM_WITH_GL "Build the OSMesa/EGL cross-check (ref/gl)" ON)
option(LFM_BUILD_TESTS "Build the doctest test suite" ON)
add_compile_options(-Wall -Wextra -ffp-contract=off -fno-fast-math)
if(LFM_NATIVE)
  add_compile_options(-march=native)
endif()
# A separate fuzzing build (clang): every library instrumented for libFuzzer, ASan and UBSan,
# any undefined behaviour fatal (so libFuzzer keeps the input as a finding); ref/fuzz/ links
# each parser's target with -fsanitize=fuzzer. Without LFM_FUZZ the same targets are built as
# replay programs that ctest runs over the committed corpus (ref/fuzz/README.md).
option(LFM_FUZZ "Build the libFuzzer targets of ref/fuzz (needs clang)" OFF)
if(LFM_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# A separate sanitizer build of the whole test suite (g++): AddressSanitizer and
# UndefinedBehaviorSanitizer, any undefined behaviour fatal. Run it with
#   cmake -S . -B build-asan -DLFM_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
#   cmake --build build-asan -j2 && ASAN_OPTIONS=detect_leaks=0 ctest --test-dir build-asan
# (leak checking off: Mesa's drivers keep allocations until exit by design).
option(LFM_SANITIZE "Build everything with -fsanitize=address,undefined (tests only)" OFF)
if(LFM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
# OpenImageIO's CMake package in Debian 12 names OpenCV's include dir; pkg-config does not.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(CGAL REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(spectra REQUIRED)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

if(LFM_WITH_GL)
  pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
  pkg_check_modules(EGL IMPORTED_TARGET egl)
endif()
add_subdirectory(raster)
add_subdirectory(ref)
if(LFM_SANITIZE)
  # Instrumented static libraries need the sanitizer runtimes wherever they are linked, and
  # code that includes their headers must be compiled the same way: Eigen allocates
  # differently under __SANITIZE_ADDRESS__ (Memory.h), so a matrix made by the library and
  # freed by uninstrumented inline code is a bad free. A find_package(lfm) consumer of an
  # installed sanitizer build gets both.
  foreach(target lfm_raster lfm_ref)
    target_compile_options(${target} INTERFACE -fsanitize=address,undefined)
    target_link_options(${target} INTERFACE -fsanitize=address,undefined)
  endforeach()
endif()

if(LFM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Installation: find_package(lfm) gives lfm::raster and lfm::ref.
include(CMakePackageConfigHelpers)
install(EXPORT lfmTargets NAMESPACE lfm:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/lfm)
configure_package_config_file(ref/lfmConfig.cmake.in ${CMAKE_BINARY_DIR}/lfmConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/lfm)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/lfmConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_BINARY_DIR}/lfmConfig.cmake ${CMAKE_BINARY_DIR}/lfmConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/lfm)
