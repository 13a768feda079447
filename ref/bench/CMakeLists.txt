# lfm_bench — benchmark workloads (`lfm bench ...`): synthetic frames, matrices and inputs that the
# benchmark subcommands time. Speed is measured here, never in tests.
file(GLOB LFM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(lfm_bench STATIC ${LFM_BENCH_SOURCES})
target_include_directories(lfm_bench PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lfm_bench PUBLIC lfm_ref lfm_raster)

# lfm_count_frame: one draw list executed on one thread, for callgrind's instruction counts
# (count_frame/lfm_count_frame.cpp says why it is not a subcommand of lfm).
add_executable(lfm_count_frame ${CMAKE_CURRENT_SOURCE_DIR}/count_frame/lfm_count_frame.cpp
                               ${CMAKE_CURRENT_SOURCE_DIR}/count_frame/texel_lines.cpp
                               ${CMAKE_CURRENT_SOURCE_DIR}/raster_frames.cpp)
target_include_directories(lfm_count_frame PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(lfm_count_frame PRIVATE lfm_raster)
