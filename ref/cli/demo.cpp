// `lfm demo`: what `./build.sh demo` runs. The bunny case end to end: the emulated scanner
// captures it, every stage runs up to a bundle, and the bundle is rendered at the case's
// held-out cameras (never captured) with the exact profile, next to the ground truth.
#include "raster/profile.h"
#include "ref/base/image_io.h"
#include "ref/cli/command.h"
#include "ref/pipeline/pipeline.h"
#include "ref/render/render.h"
#include "ref/scanner/capture.h"
#include "ref/tools/eval.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <thread>

namespace {

namespace fs = std::filesystem;

struct Options {
  std::string out = "out";
  std::string case_file = "cases/bunny.json";
  std::string method = "svd";
  int rank = 3;
};

const lfm::cli::Command reg{
    "", "demo",
    "the bunny case end to end: capture, every stage, a bundle, renders at held-out cameras",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto o = std::make_shared<Options>();
      app.add_option("--out", o->out, "output folder (created)")->capture_default_str();
      app.add_option("--case", o->case_file, "case file")->capture_default_str();
      app.add_option("--method", o->method, "svd, nmf or power")->capture_default_str();
      app.add_option("--rank", o->rank, "K")->check(CLI::Range(1, 16))->capture_default_str();
      return [o] {
        using namespace lfm;
        const auto t0 = std::chrono::steady_clock::now();
        const fs::path out = o->out;
        fs::create_directories(out);
        ProcessOptions po;
        po.resample.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
        po.resample.progress = cli::progress_enabled();
        po.factor.method = factor::parse_method(o->method);
        po.factor.rank = o->rank;
        StageTimes times;
        std::printf("demo: %s, %s K=%d\n", o->case_file.c_str(), o->method.c_str(), o->rank);
        const PipelineInput in = read_input(o->case_file, out / "capture", po.resample.threads,
                                            po.resample.progress, &times);
        ResampledLightField lf = resample_input(in, po.resample, &times);
        std::printf("  captured %zu views into %s (%.1f s); resampled %zu triangles (%.1f s)\n",
                    static_cast<std::size_t>(lf.views),
                    (out / "capture").c_str(), times.capture_s, lf.mesh.triangles.size(),
                    times.visibility_s + times.resample_s);
        const Bundle b = bundle_light_field(lf, in, po, &times, nullptr, true);
        write_bundle(b, out / "bundle", true);
        std::printf("  factorized and tiled (%.1f s): light-field error %.4f, bundle in %s\n",
                    times.factor_s + times.tile_s, b.factor_rel_error, (out / "bundle").c_str());
        const Scene scene = make_scene(*in.scene_case);
        for (const NamedCamera& cam : b.cameras) {
          const ImageU8 ours = render_frame(b, cam.view, raster::profile_exact());
          const ImageU8 truth = render_view(scene, cam.view).to_u8();
          const fs::path p = out / (cam.name + ".png"), t = out / (cam.name + ".truth.png");
          write_image(p.string(), ours);
          write_image(t.string(), truth);
          // PSNR over the pixels the object covers in either image (eval.h's rule).
          const FrameScore s = score_frame(truth, ours, plan_coverage(b, cam.view), b.background);
          std::printf("  %-11s %s  (ground truth %s, PSNR %.2f dB)\n", cam.name.c_str(), p.c_str(),
                      t.c_str(), s.psnr_db());
        }
        std::printf("demo: done in %.1f s; images are in %s/\n",
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                    out.c_str());
        return 0;
      };
    }};

}  // namespace
