// The explain page's factorization module (ref/explain/README.md, "The learner's matrix"): the emscripten output
// (JavaScript with the WebAssembly inside as base64, -sSINGLE_FILE) of factor_wasm.cpp and the
// factorization stage, compiled in by ref/explain/wasm/CMakeLists.txt. Empty when the build had
// no emscripten (LFM_EXPLAIN_WASM off): the page then says that its step 6 grid needs it.
// Linked by the `lfm` program only (target lfm_explain_wasm), so no other target waits for emcc.
#pragma once

#include <string_view>

namespace lfm {

extern const std::string_view kExplainFactorModule;

}  // namespace lfm
