# The doctest suite: one executable per tests/*_test.cpp, each test case discovered by ctest.
find_package(doctest REQUIRED)
include(doctest)
add_library(lfm_test_main STATIC test_main.cpp)
target_link_libraries(lfm_test_main PUBLIC doctest::doctest)
file(GLOB LFM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src ${LFM_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  # raster_* tests need only the rasterizer (and the GL harness's scenes): they stay
  # buildable while ref/ changes.
  if(name MATCHES "^raster_")
    target_link_libraries(${name} PRIVATE lfm_test_main lfm_raster)
  else()
    target_link_libraries(${name} PRIVATE lfm_test_main lfm_ref lfm_raster)
  endif()
  if(LFM_WITH_GL)
    target_link_libraries(${name} PRIVATE lfm_gl)
    target_compile_definitions(${name} PRIVATE LFM_WITH_GL=1)
  endif()
  # The fuzz targets' replay (ref/fuzz/): the draw-list entries, and every target's program.
  if(name STREQUAL "raster_fuzz_test")
    target_link_libraries(${name} PRIVATE lfm_draw_list_fuzz)
  elseif(name STREQUAL "fuzz_replay_test")
    target_link_libraries(${name} PRIVATE lfm_fuzz)
    add_dependencies(${name} lfm_fuzz_programs)
  endif()
  target_compile_definitions(${name} PRIVATE LFM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    LFM_BINARY_DIR="${PROJECT_BINARY_DIR}" LFM_EXE="${CMAKE_BINARY_DIR}/lfm")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  if(name STREQUAL "slurm_test")
    # Without slurm-wlm the test prints SKIPPED: ctest reports it skipped, not passed.
    doctest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_BINARY_DIR} ADD_LABELS 1
      PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED: slurm is not installed" TIMEOUT 600)
  # The tests that check implementations through the conformance kit share one export.
  elseif(name STREQUAL "conform_test" OR name STREQUAL "viewer_test" OR name STREQUAL "conform_ci_test")
    doctest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_BINARY_DIR} ADD_LABELS 1
      PROPERTIES FIXTURES_REQUIRED conform_kit)
  else()
    doctest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_BINARY_DIR} ADD_LABELS 1)
  endif()
endforeach()

# The outside renderer that conform_ci_test runs through `lfm conform run --driver command`: a
# program of its own (not a test), which renders a kit's bundle or misbehaves on request.
add_executable(conform_renderer conform_renderer.cpp)
target_link_libraries(conform_renderer PRIVATE lfm_ref lfm_raster)
set_target_properties(conform_renderer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_dependencies(conform_ci_test conform_renderer)
target_compile_definitions(conform_ci_test PRIVATE LFM_CONFORM_RENDERER="$<TARGET_FILE:conform_renderer>")

# The conformance kit of every case (tests/test_kit.h), exported once for the tests above.
add_test(NAME conform_kit_export
  COMMAND $<TARGET_FILE:lfm> conform export --out ${CMAKE_BINARY_DIR}/test-kit
          --cases-dir ${PROJECT_SOURCE_DIR}/cases --threads 2)
set_tests_properties(conform_kit_export PROPERTIES FIXTURES_SETUP conform_kit TIMEOUT 900)

# find_package(lfm) from an installed copy gives lfm::raster and lfm::ref.
add_test(NAME install_and_find_package
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR}
          -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/install
          -DWORK_DIR=${CMAKE_BINARY_DIR}/install-check -P ${CMAKE_CURRENT_SOURCE_DIR}/install/install_check.cmake)
set_tests_properties(install_and_find_package PROPERTIES TIMEOUT 600)

# The committed golden/ regenerates byte for byte from cases/ (every case, bunny included).
add_test(NAME golden_check
  COMMAND $<TARGET_FILE:lfm> golden --check --out ${PROJECT_SOURCE_DIR}/golden
          --cases-dir ${PROJECT_SOURCE_DIR}/cases)
set_tests_properties(golden_check PROPERTIES TIMEOUT 900 LABELS golden)
# The same on an x86-64 machine without AVX2 and FMA, as far as one can be emulated here: glibc's
# libm takes its SSE2 variants of log, cos, exp, pow (its FMA ones differ in the last bit for
# some arguments), and the rasterizer its SSE2 path (README "Determinism").
add_test(NAME golden_check_without_fma
  COMMAND $<TARGET_FILE:lfm> golden --check --out ${PROJECT_SOURCE_DIR}/golden
          --cases-dir ${PROJECT_SOURCE_DIR}/cases)
set_tests_properties(golden_check_without_fma PROPERTIES TIMEOUT 900 LABELS golden
  ENVIRONMENT "GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-FMA4;LFM_RASTER_ISA=sse2")

# The fused exact kernel has AVX2 and SSE2 paths chosen at run time; run the executor test
# (fused == plain on 300 cross-check scenes, every profile) once more on the SSE2 path.
add_test(NAME raster_executor_test_sse2 COMMAND raster_executor_test)
set_tests_properties(raster_executor_test_sse2 PROPERTIES ENVIRONMENT LFM_RASTER_ISA=sse2 TIMEOUT 900)
# On a CPU with AVX-512 the exact kernel's two-pixel path addresses and filters in 512-bit
# registers (raster/exact_kernel_avx512.cpp): the exact kernel's tests once more on its AVX2 path.
add_test(NAME raster_executor_test_avx2 COMMAND raster_executor_test
  "--test-case=the exact kernel*,fused == plain on glcheck scenes with LFM's repeated lookups*,fused == plain on the bc1 glcheck scenes*")
set_tests_properties(raster_executor_test_avx2 PROPERTIES ENVIRONMENT LFM_RASTER_ISA=avx2 TIMEOUT 900)
# The fused wide kernel has portable, SSE2 and F16C paths (raster/wide_kernel.h): once more on
# the portable one (the SSE2 run above covers its SSE2 path).
add_test(NAME raster_executor_test_portable COMMAND raster_executor_test)
set_tests_properties(raster_executor_test_portable PROPERTIES ENVIRONMENT LFM_RASTER_ISA=portable TIMEOUT 900)

# The frame counter callgrind runs (ref/bench/count_frame/), tested as a program.
add_dependencies(count_frame_test lfm_count_frame)
target_compile_definitions(count_frame_test PRIVATE LFM_COUNT_FRAME_EXE="$<TARGET_FILE:lfm_count_frame>")
