# lfm::ref — the LFM stages, one file per stage (see README "Architecture").
file(GLOB LFM_REF_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
file(GLOB LFM_REF_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
add_library(lfm_ref ${LFM_REF_SOURCES})
add_library(lfm::ref ALIAS lfm_ref)
set_target_properties(lfm_ref PROPERTIES EXPORT_NAME ref OUTPUT_NAME lfm_ref)
target_include_directories(lfm_ref PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(lfm_ref PUBLIC lfm_raster Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::OIIO CGAL::CGAL tinyobjloader::tinyobjloader Spectra::Spectra)
# SHA-256 of the golden images (golden.cpp): OpenSSL's libcrypto, found with pkg-config and
# linked by its full path, not as PkgConfig::CRYPTO: the exported static lfm_ref then names a
# library file that a find_package(lfm) consumer links without an imported target.
pkg_check_modules(CRYPTO REQUIRED libcrypto)
target_include_directories(lfm_ref PRIVATE ${CRYPTO_INCLUDE_DIRS})
target_link_libraries(lfm_ref PRIVATE ${CRYPTO_LINK_LIBRARIES})
install(TARGETS lfm_ref EXPORT lfmTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES ${LFM_REF_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ref)

# The `lfm` program: one tool, many subcommands. Each ref/cli/*.cpp registers its own
# subcommands (see cli/command.h), so the CLI stays thin and files do not collide.
file(GLOB LFM_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(lfm ${LFM_CLI_SOURCES})
target_link_libraries(lfm PRIVATE lfm_ref lfm_raster lfm_bench CLI11::CLI11 PkgConfig::OIIO)
if(LFM_WITH_GL)
  target_link_libraries(lfm PRIVATE lfm_gl)
  target_compile_definitions(lfm PRIVATE LFM_WITH_GL=1)
endif()
target_compile_definitions(lfm PRIVATE LFM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
install(TARGETS lfm RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
