// lfm explain: the algorithm shown step by step for one triangle, as a web page of pictures
// from a real run (ref/explain/explain.h).
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/scene/case.h"
#include "ref/explain/explain.h"
#include "ref/explain/wasm/factor_module.h"
#include "ref/resampling/view_resampling.h"

#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>

namespace {

namespace fs = std::filesystem;

struct ExplainArgs {
  lfm::ExplainOptions o;
  std::string out, capture_dir, matrices;
  int threads = 0;
};

// good.txt and bad.txt: beside the case (cases/matrices), else the source tree's.
fs::path default_matrices(const std::string& input) {
  const fs::path beside = fs::path(input).parent_path() / "matrices";
  if (fs::exists(beside / lfm::kExplainGoodMatrix)) return beside;
  return fs::path(LFM_SOURCE_DIR) / "cases" / "matrices";
}

int run_explain(ExplainArgs a) {
  a.o.threads = a.threads > 0 ? a.threads : lfm::cli::default_threads();
  a.o.capture_dir = a.capture_dir;
  a.o.matrices_dir = a.matrices.empty() ? default_matrices(a.o.input) : fs::path(a.matrices);
  a.o.progress = true;
  using lfm::cli::option_value;  // a bad spelling is a usage error (exit 2), named with its option
  if (!a.o.view_interpolation.empty())
    option_value("--view-interp", [&] { return lfm::view_interpolation_from_string(a.o.view_interpolation); });
  if (a.o.view_resolution != 0)
    option_value("--view-res", [&] { lfm::check_view_resolution(a.o.view_resolution); return 0; });
  lfm::check_explain_out(a.out);
  std::vector<lfm::ExplainData> pages;
  try {
    pages = lfm::explain_prepare_all(a.o);
  } catch (const std::exception& e) {
    // Never a blank page: the folder says what went wrong too.
    std::fprintf(stderr, "lfm explain: error: %s\n", e.what());
    if (lfm::write_explain_error_page(e.what(), a.out))
      std::fprintf(stderr, "lfm explain: %s/index.html says the same\n", a.out.c_str());
    return lfm::cli::kExitError;  // the input cannot be explained (ref/cli/README.md "Exit statuses")
  }
  for (lfm::ExplainData& p : pages) p.factor_module = lfm::kExplainFactorModule;  // step 6's grid factorizes with it
  lfm::write_explain_pages(pages, a.out);
  const lfm::ExplainData& d = pages.front();
  std::printf("triangle %d%s: %s\n", d.triangle, d.default_triangle ? " (default)" : "", d.why.c_str());
  std::printf("matrix of vertex %d: %lld x %lld; %zu passes; %s, K = %d\n", d.vertex,
              static_cast<long long>(d.matrix.row_count()), static_cast<long long>(d.matrix.column_count()),
              d.passes.size(), d.method.c_str(), d.rank);
  for (std::size_t i = 1; i < pages.size(); ++i)
    std::printf("triangle %d: %s; %s/%s\n", pages[i].triangle, pages[i].why.c_str(), a.out.c_str(), pages[i].page_file.c_str());
  std::printf("wrote %s/index.html (open it in a browser; --triangle T explains another triangle)\n", a.out.c_str());
  return lfm::cli::kExitOk;
}

const lfm::cli::Command explain_cmd{
    "", "explain",
    "the algorithm step by step for one triangle: a web page of pictures from a real run",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<ExplainArgs>();
      app.add_option("INPUT", a->o.input, "a case file (captured first), a bundle folder (lfm process) or a capture folder")
          ->required();
      app.add_option("--triangle", a->o.triangle, "the triangle to explain (default: a well-observed one, printed)");
      app.add_option("--triangles", a->o.triangles,
                     "more triangles, T1,T2,...: a page each (DIR/triangle-T.html), linked from every page and opened "
                     "by clicking the triangle in step 2")
          ->delimiter(',')
          ->check(CLI::Range(0, std::numeric_limits<int>::max()));
      app.add_option("--method", a->o.method, "svd, nmf or power (default: the bundle's, else svd)");
      app.add_option("--rank", a->o.rank, "K, the number of terms (default: the bundle's, else 3)")->check(CLI::Range(1, 16));
      app.add_option("--out", a->out, "the page's folder (DIR/index.html); replaced whole")->required();
      app.add_option("--capture-dir", a->capture_dir,
                     "a case: capture here and keep it (default: a temporary folder); a bundle: its photographs "
                     "(default BUNDLE/capture)");
      app.add_option("--matrices", a->matrices, "folder of good.txt and bad.txt (default: cases/matrices)");
      app.add_option("--view-res", a->o.view_resolution,
                     "a case: N of every view map, one of the pipeline's resolutions (default: a resolution per vertex, as lfm process)");
      app.add_option("--view-interp", a->o.view_interpolation,
                     "a case: the views' blend inside each map's hull, mls (default, as lfm process: the fit, drawn beside "
                     "the Delaunay triangulation) or delaunay (the paper's blend)");
      app.add_option("--threads", a->threads, "threads (0: all; the page does not depend on it)");
      return [a] { return run_explain(*a); };
    }};

}  // namespace
