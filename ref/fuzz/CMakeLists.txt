# lfm_fuzz — a fuzz target for every file format lfm reads (ref/fuzz/README.md). Each target is a
# program lfm_fuzz_NAME: with -DLFM_FUZZ=ON (clang) the libFuzzer fuzzer, instrumented with
# ASan and UBSan (the top-level CMakeLists.txt); in every other build a replay program that runs
# the same LLVMFuzzerTestOneInput on files, which ctest runs over the committed corpus.
#
# Two libraries: lfm_draw_list_fuzz (the draw-list targets; raster/ and the wire format only, so
# the raster tests that replay it do not need lfm_ref) and lfm_fuzz (every target's table).
add_library(lfm_draw_list_fuzz STATIC ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_draw_list.cpp)
target_include_directories(lfm_draw_list_fuzz PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lfm_draw_list_fuzz PUBLIC lfm_gl lfm_raster)

add_library(lfm_fuzz STATIC ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_targets.cpp)
target_link_libraries(lfm_fuzz PUBLIC lfm_draw_list_fuzz lfm_ref lfm_raster)

# The names of fuzz_targets.cpp's table, in its order (tests check that the two agree).
set(LFM_FUZZ_TARGETS mesh_obj mesh_off mesh_ply calibration case_json bundle_manifest lfr lfmat
    matrix_text kit_manifest draw_list draw_list_file)
if(NOT LFM_FUZZ)
  add_library(lfm_fuzz_replay OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/main/replay_main.cpp)
  target_include_directories(lfm_fuzz_replay PRIVATE ${PROJECT_SOURCE_DIR})
endif()
set(programs)
foreach(name ${LFM_FUZZ_TARGETS})
  set(program lfm_fuzz_${name})
  if(LFM_FUZZ)
    add_executable(${program} ${CMAKE_CURRENT_SOURCE_DIR}/main/fuzz_entry.cpp)
    target_link_options(${program} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${program} ${CMAKE_CURRENT_SOURCE_DIR}/main/fuzz_entry.cpp $<TARGET_OBJECTS:lfm_fuzz_replay>)
  endif()
  target_compile_definitions(${program} PRIVATE LFM_FUZZ_TARGET="${name}")
  target_link_libraries(${program} PRIVATE lfm_fuzz)
  list(APPEND programs ${program})
endforeach()
add_custom_target(lfm_fuzz_programs DEPENDS ${programs})
