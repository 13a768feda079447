# lfm_gl — the OpenGL cross-check: renders a raster::DrawList through real OpenGL
# (OSMesa with llvmpipe or softpipe; EGL on a GPU) so raster/ can be compared with it.
#
# Two targets: lfm_gl_worker, a small program that owns one GL context (Gallium OSMesa fixes
# its driver once per process, so each driver needs its own process), and lfm_gl, the library
# the tests and `lfm glcheck` link: it starts workers, and holds the random scenes and the
# comparison. Only the worker links GL.
file(GLOB LFM_GL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
file(GLOB LFM_GL_WORKER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/worker/*.cpp)

add_executable(lfm_gl_worker ${LFM_GL_WORKER_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/gl_wire.cpp)
target_include_directories(lfm_gl_worker PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(lfm_gl_worker PRIVATE lfm_raster PkgConfig::OSMESA ${CMAKE_DL_LIBS})
if(EGL_FOUND)
  target_link_libraries(lfm_gl_worker PRIVATE PkgConfig::EGL)
  target_compile_definitions(lfm_gl_worker PRIVATE LFM_HAVE_EGL=1)
endif()
install(TARGETS lfm_gl_worker RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_library(lfm_gl STATIC ${LFM_GL_SOURCES})
target_include_directories(lfm_gl PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lfm_gl PUBLIC lfm_raster nlohmann_json::nlohmann_json PRIVATE PkgConfig::OIIO)
# The worker this build made; an installed lfm finds the one installed beside it first.
target_compile_definitions(lfm_gl PRIVATE LFM_GL_WORKER_PATH="$<TARGET_FILE:lfm_gl_worker>")
add_dependencies(lfm_gl lfm_gl_worker)
