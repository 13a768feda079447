// lfm adapt: the adaptive-rank bundle of the same interior PSNR as a fixed-rank one, and what
// it saves (ref/studies/adapt.h).
#include "raster/atomic_file.h"
#include "ref/base/json_text.h"
#include "ref/base/progress.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/studies/adapt.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <memory>

namespace {

struct AdaptArgs {
  std::string case_file, out;
  lfm::AdaptOptions o;
  bool json = false;
};

const lfm::cli::Command adapt_cmd{
    "", "adapt",
    "the adaptive-rank bundle (per vertex the smallest rank meeting a PSNR target) of the same "
    "interior PSNR as a fixed-rank bundle, and the bytes and fragments it saves",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<AdaptArgs>();
      a->o.threads = lfm::cli::default_threads();
      app.add_option("CASE", a->case_file, "case file")->required();
      app.add_option("--out", a->out, "output folder: capture/, fixed/ and adaptive/ bundles")->required();
      app.add_option("--method", a->o.method, "svd, nmf or power")->capture_default_str();
      app.add_option("--rank", a->o.rank, "K of the fixed-rank bundle")->check(CLI::Range(1, 16))->capture_default_str();
      app.add_option("--max-rank", a->o.max_rank, "the adaptive bundle's most terms per vertex (0: 2 K)")
          ->check(CLI::Range(0, 16))->capture_default_str();
      lfm::cli::add_view_res_option(app, a->o.view_resolution, "view-map resolution, default the pipeline's");
      lfm::cli::add_view_interp_option(app, a->o.view_interpolation, "view interpolation, default the pipeline's");
      app.add_option("--sizes", a->o.sizes, "triangle size classes (comma separated)")->delimiter(',');
      app.add_option("--tolerance", a->o.tolerance_db, "interior PSNR match, dB")->capture_default_str();
      app.add_option("--threads", a->o.threads, "threads (outputs do not depend on it)")->check(lfm::cli::kThreadsCheck);
      app.add_flag("--json", a->json, "print one JSON object");
      return [a] {
        a->o.progress = lfm::stderr_is_terminal();
        lfm::lock_output_folder(a->out);  // a second run into the same --out refuses
        const lfm::AdaptResult r = lfm::run_adapt(a->case_file, a->o, a->out);
        if (a->json) std::cout << lfm::json_text(lfm::adapt_json(r)) << "\n";
        else std::fputs(lfm::adapt_text(r).c_str(), stdout);
        return r.matched ? lfm::cli::kExitOk : lfm::cli::kExitFailure;
      };
    }};

}  // namespace
