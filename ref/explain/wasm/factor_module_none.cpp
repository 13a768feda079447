// kExplainFactorModule for a build without emscripten (LFM_EXPLAIN_WASM off): empty, and the
// page's step 6 says why its grid cannot factorize (factor_module.h).
#include "ref/explain/wasm/factor_module.h"

namespace lfm {

const std::string_view kExplainFactorModule;

}  // namespace lfm
