# lfm::ref — the LFM stages, one file per stage, grouped by phase in the order the data flows
# (see README "Architecture"). Each folder depends only on the folders above it in this list.
set(LFM_REF_PHASES
  base           # files, images, text matrices, charts: no LFM knowledge
  scene          # case, material, mesh (ParseSDF), calibration (ReadCalibFile), frames (GenVerInfo)
  scanner        # the emulated scanner: photographs and ground truth from a case
  resampling     # CalcVisibility, ResampleLF, view maps, decomposition, CheckResampling, files
  factorization  # SVD/PCA, NMF, power iteration; CalcDecomp over every matrix
  bundle         # TileToImage and the bundle format
  render         # a bundle and a camera become a pass plan and a draw list
  compare        # verify: comparing two images, exactly or within a tolerance
  pipeline       # the spine: one function per stage, in data-flow order
  # The products built on the stages, each in its own folder with its README:
  explain        # the teaching page: the algorithm step by step for one triangle (lfm explain)
  studies        # the measurements: eval and its budget, sweep and charts, adapt, the model
                 # library and its Slurm scripts, the stability map
  golden         # golden images (lfm golden) and the demo
  conform)       # the conformance kit (lfm conform) and the WebGL viewer (lfm view)
set(LFM_REF_SOURCES)
foreach(phase ${LFM_REF_PHASES})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${phase}/*.cpp)
  file(GLOB headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${phase}/*.h)
  list(APPEND LFM_REF_SOURCES ${sources})
  install(FILES ${headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ref/${phase})
endforeach()
# Texts that commands write are compiled in from the files themselves (ref/embed_texts.cmake),
# so each exists once: the renderer specification and the kit's README that `lfm conform
# export` copies into a kit, and golden/README.md that `lfm golden` writes.
function(lfm_embed_texts output include)
  set(texts)
  set(files)
  foreach(pair ${ARGN})
    string(REPLACE "=" ";" parts "${pair}")
    list(GET parts 1 file)
    list(APPEND texts "${pair}")
    list(APPEND files "${file}")
  endforeach()
  string(REPLACE ";" "|" texts_arg "${texts}")  # "|" between pairs: no list escaping through -D
  add_custom_command(OUTPUT ${output}
    COMMAND ${CMAKE_COMMAND} -DOUTPUT=${output} -DINCLUDE=${include} -DTEXTS=${texts_arg}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_texts.cmake
    DEPENDS ${files} ${CMAKE_CURRENT_SOURCE_DIR}/embed_texts.cmake
    COMMENT "Embedding ${include}'s texts" VERBATIM)
endfunction()
lfm_embed_texts(${CMAKE_CURRENT_BINARY_DIR}/conform_texts.cpp ref/conform/conform_kit.h
  kKitReadme=${CMAKE_CURRENT_SOURCE_DIR}/conform/KIT_README.md
  kRendererSpec=${CMAKE_CURRENT_SOURCE_DIR}/conform/SPEC.md)
lfm_embed_texts(${CMAKE_CURRENT_BINARY_DIR}/golden_texts.cpp ref/golden/golden.h
  kGoldenReadme=${PROJECT_SOURCE_DIR}/golden/README.md)
list(APPEND LFM_REF_SOURCES ${CMAKE_CURRENT_BINARY_DIR}/conform_texts.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/golden_texts.cpp)
add_library(lfm_ref ${LFM_REF_SOURCES})
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/base/version.cpp PROPERTIES
  COMPILE_DEFINITIONS LFM_VERSION="${PROJECT_VERSION}")
# The fuzz build (-DLFM_FUZZ=ON, ref/fuzz/README.md) optimizes what the fuzz targets run: the
# phases up to bundle, which hold every reader but the kit's, and conform/conform_kit.cpp. The
# later phases are only linked (the kit reader's file names them), so they are compiled at
# -O0, still instrumented: the build then takes a fraction of the time on a small machine.
if(LFM_FUZZ)
  foreach(phase render compare pipeline explain studies golden conform)
    file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${phase}/*.cpp)
    list(REMOVE_ITEM sources ${CMAKE_CURRENT_SOURCE_DIR}/conform/conform_kit.cpp)
    set_source_files_properties(${sources} PROPERTIES COMPILE_OPTIONS -O0)
  endforeach()
  # clang refuses a narrowing brace initializer that g++ accepts with a warning (a long long
  # into EvalCamera's double like_db there).
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/studies/library.cpp PROPERTIES
    COMPILE_OPTIONS "-O0;-Wno-c++11-narrowing")
endif()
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
# zlib (deflate) for the stored form of vector-quantized atlases (ref/bundle/vq.h), linked by
# its full path as libcrypto is, for the same reason.
pkg_check_modules(ZLIB_PC REQUIRED zlib)
target_include_directories(lfm_ref PRIVATE ${ZLIB_PC_INCLUDE_DIRS})
target_link_libraries(lfm_ref PRIVATE ${ZLIB_PC_LINK_LIBRARIES})
# BC1 encoding of compressed bundles (ref/bundle/compress.h): libsquish (Debian libsquish-dev),
# linked by its full path like libcrypto; the version compress.cpp records in manifests.
pkg_check_modules(SQUISH REQUIRED libsquish=1.15)
target_include_directories(lfm_ref PRIVATE ${SQUISH_INCLUDE_DIRS})
target_link_libraries(lfm_ref PRIVATE ${SQUISH_LINK_LIBRARIES})
install(TARGETS lfm_ref EXPORT lfmTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

# The OpenGL harness (worker program, wire format, random scenes, comparison, cross-check) and
# the benchmark workloads are part of the tool, not of the tests. After them, before the
# program: ref/fuzz/, a fuzz target for every reader (it reads draw lists through ref/gl/).
# The folders after the phases, in layer order: bench, gl, fuzz, cli.
if(LFM_WITH_GL)
  add_subdirectory(gl)
endif()
add_subdirectory(bench)
if(LFM_WITH_GL)
  add_subdirectory(fuzz)
endif()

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
# The explain page's WebAssembly module, linked into lfm (explain/README.md).
add_subdirectory(explain/wasm)
install(TARGETS lfm RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
