# lfm::raster — the exact multi-pass rasterizer. No dependencies beyond the standard library
# and threads, so any renderer's test suite can link it.
file(GLOB LFM_RASTER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
file(GLOB LFM_RASTER_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
add_library(lfm_raster ${LFM_RASTER_SOURCES})
add_library(lfm::raster ALIAS lfm_raster)
set_target_properties(lfm_raster PROPERTIES EXPORT_NAME raster OUTPUT_NAME lfm_raster)
target_include_directories(lfm_raster PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(lfm_raster PUBLIC Threads::Threads)
install(TARGETS lfm_raster EXPORT lfmTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES ${LFM_RASTER_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/raster)
