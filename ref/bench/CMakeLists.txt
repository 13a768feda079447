# lfm_bench — benchmark workloads (`lfm bench ...`): synthetic frames, matrices and inputs that the
# benchmark subcommands time. Speed is measured here, never in tests.
file(GLOB LFM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(lfm_bench STATIC ${LFM_BENCH_SOURCES})
target_include_directories(lfm_bench PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lfm_bench PUBLIC lfm_ref lfm_raster)
