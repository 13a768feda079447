// lfm capture / truth / bench capture: the emulated scanner (ref/scanner/capture.h; the
// benchmark is ref/bench/pipeline_bench.h's). lfm visibility is ref/cli/visibility.cpp.
#include "raster/atomic_file.h"
#include "ref/base/json_text.h"
#include "ref/base/progress.h"
#include "ref/bench/pipeline_bench.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/pipeline/pipeline.h"
#include "ref/resampling/visibility.h"
#include "ref/scanner/capture.h"
#include "ref/scene/calibration.h"
#include "ref/scene/case.h"
#include "ref/scene/frames.h"
#include "ref/scene/mesh.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <memory>

namespace {

using lfm::cli::default_threads;

struct CaptureOpts {
  std::string case_file, out;
  int threads = default_threads();
  bool json = false;
};
const lfm::cli::Command capture_cmd{
    "", "capture", "emulate a 3D scan: render a case's rig into mesh + images + calibration",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto o = std::make_shared<CaptureOpts>();
      app.add_option("CASE", o->case_file, "case file (cases/*.json)")->required();
      app.add_option("--out", o->out, "output folder (created)")->required();
      app.add_option("--threads", o->threads, "worker threads (output does not depend on it)")
          ->check(lfm::cli::kThreadsCheck);
      app.add_flag("--json", o->json, "print one JSON object with the counts and time");
      return [o] {
        const lfm::Case c = lfm::read_case(o->case_file);
        lfm::lock_output_folder(o->out);  // a second run into the same --out refuses
        lfm::StageTimes times;
        const lfm::PipelineInput in =
            lfm::capture_case(c, o->out, o->threads, lfm::stderr_is_terminal(), &times);
        const int views = static_cast<int>(in.calibration.views.size());
        if (o->json)
          std::cout << lfm::json_text(nlohmann::json{{"case", c.name}, {"out", o->out}, {"views", views},
                                                     {"capture_s", times.capture_s}})
                    << "\n";
        else
          std::printf("%s: %d views written to %s in %.2f s\n", c.name.c_str(), views,
                      o->out.c_str(), times.capture_s);
        return lfm::cli::kExitOk;
      };
    }};

struct TruthOpts {
  std::string case_file, camera, out, sampling = "supersampled";
};
const lfm::cli::Command truth_cmd{
    "", "truth", "render the ground-truth image of a case for any camera",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto o = std::make_shared<TruthOpts>();
      app.add_option("CASE", o->case_file, "case file (cases/*.json)")->required();
      app.add_option("--camera", o->camera,
                     "a render_cameras name, or a rig camera index (then the image equals the "
                     "captured one)")
          ->required();
      app.add_option("--out", o->out, "image file: .png/.bmp/.jpg 8-bit sRGB, .exr floats")
          ->required();
      app.add_option("--sampling", o->sampling,
                     "supersampled (4 samples per pixel, as the photographs) or centre (one at the "
                     "pixel centre, like the renderer's frame: lfm eval's like-for-like truth)")
          ->check(CLI::IsMember({"supersampled", "centre"}))
          ->capture_default_str();
      return [o] {
        const lfm::Case c = lfm::read_case(o->case_file);
        const lfm::Scene scene = lfm::make_scene(c);
        const lfm::CameraView view = lfm::find_camera(c, scene.mesh, o->camera);
        lfm::write_truth(scene, view, o->out,
                         o->sampling == "centre" ? lfm::PixelSampling::centre : lfm::PixelSampling::supersampled);
        return lfm::cli::kExitOk;
      };
    }};

struct BenchOpts {
  std::string case_file = std::string(LFM_SOURCE_DIR) + "/cases/bunny.json";
  int threads = default_threads();
  bool json = false, keep = false;
  std::string out;
};
const lfm::cli::Command bench_capture_cmd{
    "bench", "capture", "time capture and visibility of a case (default: the bunny)",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto o = std::make_shared<BenchOpts>();
      app.add_option("--case", o->case_file, "case file")->capture_default_str();
      app.add_option("--threads", o->threads, "worker threads")->check(lfm::cli::kThreadsCheck);
      app.add_option("--out", o->out, "capture folder to write and keep (default: a temporary one)");
      app.add_flag("--json", o->json, "print one JSON object");
      return [o] {
        lfm::bench::CaptureBenchOptions bo;
        bo.case_file = o->case_file;
        bo.threads = o->threads;
        bo.out = o->out;
        bo.progress = lfm::stderr_is_terminal();
        const nlohmann::json j = lfm::bench::run_capture_bench(bo);
        if (o->json) {
          std::cout << lfm::json_text(j) << "\n";
        } else {
          std::printf("%s: %d views %dx%d, %d triangles, %d threads\n",
                      j["case"].get<std::string>().c_str(), j["views"].get<int>(),
                      j["width"].get<int>(), j["height"].get<int>(), j["triangles"].get<int>(),
                      o->threads);
          std::printf("capture_s %.3f\nvisibility_s %.3f\npeak_mb %.1f\n", j["capture_s"].get<double>(),
                      j["visibility_s"].get<double>(), j["peak_mb"].get<double>());
        }
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
