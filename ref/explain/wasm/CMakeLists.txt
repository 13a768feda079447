# The explain page's factorization module (ref/explain/README.md, "The learner's matrix"): the factorization stage compiled to
# WebAssembly by emscripten's em++, embedded into the `lfm` program (target lfm_explain_wasm,
# linked by lfm only, so no other target waits for emcc) and from there into every page.
find_program(LFM_EMXX em++)
set(default OFF)
if(LFM_EMXX)
  set(default ON)
endif()
option(LFM_EXPLAIN_WASM "compile the explain page's factorization to WebAssembly (needs emscripten)"
       ${default})
if(NOT LFM_EXPLAIN_WASM OR NOT LFM_EMXX)
  add_library(lfm_explain_wasm STATIC factor_module_none.cpp)
  target_include_directories(lfm_explain_wasm PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(lfm PRIVATE lfm_explain_wasm)
  return()
endif()

# This machine's log and cos at the random numbers' arguments (libm_table.cpp says why).
add_executable(lfm_libm_table libm_table.cpp ${PROJECT_SOURCE_DIR}/ref/factorization/factor_detail.cpp)
target_include_directories(lfm_libm_table PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(lfm_libm_table PRIVATE Eigen3::Eigen)
set(table ${CMAKE_CURRENT_BINARY_DIR}/libm_table_data.cpp)
add_custom_command(OUTPUT ${table}
  COMMAND lfm_libm_table > ${table}.tmp
  COMMAND ${CMAKE_COMMAND} -E rename ${table}.tmp ${table}
  DEPENDS lfm_libm_table COMMENT "Tabulating the native log and cos for the WebAssembly module" VERBATIM)

# nlohmann/json without the rest of /usr/include (glibc's headers must not reach em++).
get_target_property(json_include nlohmann_json::nlohmann_json INTERFACE_INCLUDE_DIRECTORIES)
find_path(LFM_JSON_INCLUDE nlohmann/json.hpp HINTS ${json_include})
set(json_dir ${CMAKE_CURRENT_BINARY_DIR}/json-include)
file(MAKE_DIRECTORY ${json_dir})
file(CREATE_LINK ${LFM_JSON_INCLUDE}/nlohmann ${json_dir}/nlohmann SYMBOLIC)
get_target_property(eigen_include Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)

set(stage ${PROJECT_SOURCE_DIR}/ref/factorization)
set(sources ${CMAKE_CURRENT_SOURCE_DIR}/factor_wasm.cpp ${CMAKE_CURRENT_SOURCE_DIR}/native_libm.cpp
  ${stage}/factorization.cpp ${stage}/factor_svd.cpp ${stage}/factor_nmf.cpp ${stage}/factor_power.cpp
  ${stage}/factor_detail.cpp ${stage}/factor_json.cpp ${stage}/factor_options.cpp
  ${stage}/packed_product.cpp
  ${PROJECT_SOURCE_DIR}/ref/base/eigen_blocking.cpp ${PROJECT_SOURCE_DIR}/ref/base/huge_pages.cpp)
file(GLOB stage_headers ${stage}/*.h)
set(module ${CMAKE_CURRENT_BINARY_DIR}/lfm_factor.js)
# Flags, each for a reason (ref/explain/README.md, "Bit for bit"):
#  -msimd128 -msse2         Eigen takes its SSE2 code path, as on x86-64, through emscripten's
#                           SSE2 translation: the same packets, so the same summation order;
#  -fgnuc-version=10 and    Eigen guards GCC-bug workarounds (x86 inline assembly: register
#  -D__asm__(...)=          hints, minpd) by the GCC version clang reports; 10 selects the
#                           intrinsics, and the remaining empty register hints are dropped;
#  -sWASM_ASYNC_COMPILATION=0  the module is ready when its script has run (a page opened
#                           from the file system, and the test's DOM dump, need no wait);
#  -fexceptions             the stage throws std::invalid_argument for a bad matrix;
#  no -ffast-math           IEEE arithmetic, as the native build.
add_custom_command(OUTPUT ${module}
  COMMAND ${CMAKE_COMMAND} -E env NODE_PATH=/usr/share/nodejs
          ${LFM_EMXX} -std=c++20 -O2 -msimd128 -msse2 -fgnuc-version=10 "-D__asm__(...)="
          -DEIGEN_DONT_PARALLELIZE -I${PROJECT_SOURCE_DIR} -I${eigen_include}
          -isystem ${CMAKE_CURRENT_SOURCE_DIR}/include -isystem ${json_dir}
          ${sources} ${table} -o ${module} -fexceptions
          -sMODULARIZE=1 -sEXPORT_NAME=LfmFactorModule -sSINGLE_FILE=1 -sENVIRONMENT=web
          -sALLOW_MEMORY_GROWTH=1 -sWASM_ASYNC_COMPILATION=0 -sEXPORTED_FUNCTIONS=_lfm_factor_json,_lfm_libm_misses,_malloc,_free
          -sEXPORTED_RUNTIME_METHODS=ccall
  DEPENDS ${sources} ${table} ${stage_headers} ${PROJECT_SOURCE_DIR}/ref/base/eigen_blocking.h
          ${CMAKE_CURRENT_SOURCE_DIR}/include/mmintrin.h
  COMMENT "Compiling the explain page's factorization to WebAssembly (em++)" VERBATIM)

set(embedded ${CMAKE_CURRENT_BINARY_DIR}/factor_module.cpp)
add_custom_command(OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${embedded} -DINCLUDE=ref/explain/wasm/factor_module.h
          -DTEXTS=kExplainFactorModule=${module} -P ${PROJECT_SOURCE_DIR}/ref/embed_texts.cmake
  DEPENDS ${module} ${PROJECT_SOURCE_DIR}/ref/embed_texts.cmake
  COMMENT "Embedding the WebAssembly module" VERBATIM)
add_library(lfm_explain_wasm STATIC ${embedded})
target_include_directories(lfm_explain_wasm PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(lfm PRIVATE lfm_explain_wasm)
