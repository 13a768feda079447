// The learner's matrix on the explain page (step 6): the factorization stage itself, compiled
// to WebAssembly by emcc (ref/explain/wasm/CMakeLists.txt), so the page factorizes what the
// learner types with the code `lfm factor` runs, not a second implementation in JavaScript.
// lfm_factor_json takes the matrix as rows x cols doubles (row-major), a method and a rank,
// and returns what `lfm factor FILE --method M --rank K --trace --json` prints for the text
// file of those numbers: the same FactorOptions (the command's defaults for solver, NMF start and updates, iterations and
// tolerance), the same JSON writers (ref/factorization/factor_json.h) and json_text.
// An input the command refuses gives {"error": MESSAGE} with the stage's message.
// The numbers arrive as doubles, not as text: emscripten 3.1.6's libc++ has no floating-point
// std::from_chars, which ref/base/matrix_io.cpp parses with. The page converts each entry with
// JavaScript's Number(), which like from_chars rounds a decimal correctly (to nearest, ties to
// even), after checking it against from_chars's syntax, so both reach the same double.
#include "ref/base/json_text.h"
#include "ref/factorization/factor_json.h"
#include "ref/factorization/factorization.h"

#include <emscripten/emscripten.h>
#include <nlohmann/json.hpp>

#include <exception>
#include <stdexcept>
#include <string>

namespace {

std::string factor_json_text(const double* values, int rows, int cols, const char* name,
                             const char* method, int rank) {
  using namespace lfm::factor;
  try {
    if (rows < 1 || cols < 1) throw std::invalid_argument("the matrix is empty");
    Eigen::MatrixXd a(rows, cols);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) a(i, j) = values[i * cols + j];
    FactorOptions o;  // lfm factor's defaults: fast svd, NNDSVD start, HALS, default stops
    o.method = parse_method(method);
    if (rank < 1) throw std::invalid_argument("the rank K must be at least 1");
    o.rank = rank;
    nlohmann::json trace = nlohmann::json::array();
    o.trace = [&](const TraceStep& s) { trace.push_back(trace_step_json(s)); };
    const Factorization f = factorize(a, o);
    nlohmann::json j = factorization_json(name, a, f);
    j["trace"] = std::move(trace);
    return lfm::json_text(j, 2);
  } catch (const std::exception& e) {
    return lfm::json_text(nlohmann::json{{"error", e.what()}}, 2);
  }
}

}  // namespace

extern "C" {

// The returned text lives until the next call (the page copies it at once).
EMSCRIPTEN_KEEPALIVE const char* lfm_factor_json(const double* values, int rows, int cols,
                                                 const char* name, const char* method, int rank) {
  static std::string out;
  out = factor_json_text(values, rows, cols, name, method, rank);
  return out.c_str();
}

}  // extern "C"
