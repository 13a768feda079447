// `lfm demo`: what `./build.sh demo` runs (ref/golden/demo.h): the bunny case end to end, the
// bundle rendered at the case's held-out cameras next to the ground truth.
#include "ref/base/progress.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/factorization/factorization.h"
#include "ref/golden/demo.h"

#include <chrono>
#include <cstdio>
#include <memory>

namespace {

const lfm::cli::Command reg{
    "", "demo",
    "the bunny case end to end: capture, every stage, a bundle, renders at held-out cameras",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto o = std::make_shared<lfm::DemoOptions>();
      auto out = std::make_shared<std::string>("out");
      app.add_option("--out", *out, "output folder (created)")->capture_default_str();
      app.add_option("--case", o->case_file, "case file")->capture_default_str();
      app.add_option("--method", o->method, "svd, nmf or power")->capture_default_str();
      app.add_option("--rank", o->rank, "K")->check(CLI::Range(1, 16))->capture_default_str();
      return [o, out] {
        const auto t0 = std::chrono::steady_clock::now();
        lfm::cli::option_value("--method", [&] { return lfm::factor::parse_method(o->method); });
        o->out = *out;
        o->threads = lfm::cli::default_threads();
        o->progress = lfm::stderr_is_terminal();
        lfm::DemoSteps steps;
        steps.captured = [](const lfm::DemoCaptured& c) {
          std::printf("  captured %zu views into %s (%.1f s); resampled %zu triangles (%.1f s)\n",
                      c.views, c.capture_dir.c_str(), c.capture_s, c.triangles, c.resample_s);
        };
        steps.bundled = [](const lfm::DemoBundled& b) {
          std::printf("  factorized and tiled (%.1f s): light-field error %.4f, bundle in %s\n",
                      b.factor_s, b.factor_rel_error, b.bundle_dir.c_str());
        };
        steps.rendered = [](const lfm::DemoFrame& f) {
          std::printf("  %-11s %s  (ground truth %s, PSNR %.2f dB)\n", f.camera.c_str(),
                      f.image.c_str(), f.truth.c_str(), f.psnr_db);
        };
        steps.started = [o] {
          std::printf("demo: %s, %s K=%d\n", o->case_file.c_str(), o->method.c_str(), o->rank);
          std::fflush(stdout);
        };
        lfm::run_demo(*o, steps);
        std::printf("demo: done in %.1f s; images are in %s/\n",
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                    o->out.c_str());
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
