// lfm capture / truth / visibility / bench capture: the emulated scanner and visibility stage.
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
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>

namespace {

namespace fs = std::filesystem;

using lfm::cli::default_threads;
using lfm::cli::peak_rss_mb;

// A capture folder (mesh.obj + calibration.txt) or a case file (its mesh and rig cameras).
lfm::PipelineInput load_input(const std::string& path) {
  return lfm::is_case_file(path) ? lfm::case_geometry(lfm::read_case(path)) : lfm::read_capture(path);
}

nlohmann::json stats_json(const lfm::Visibility& vis) {
  const lfm::VisibilityStats s = lfm::visibility_stats(vis);
  nlohmann::json j;
  j["views"] = vis.views;
  j["triangles"] = vis.triangles;
  j["triangles_per_view"] = {{"min", s.min_per_view}, {"max", s.max_per_view},
                             {"mean", s.mean_per_view}, {"counts", vis.triangles_per_view()}};
  nlohmann::json hist = nlohmann::json::array();
  for (std::size_t i = 0; i < s.histogram_counts.size(); ++i)
    hist.push_back({{"views_from", s.histogram_edges[i]},
                    {"views_to", s.histogram_edges[i + 1] - 1},
                    {"triangles", s.histogram_counts[i]}});
  j["views_per_triangle"] = {{"min", s.min_per_triangle},   {"max", s.max_per_triangle},
                             {"mean", s.mean_per_triangle}, {"unseen", s.triangles_unseen},
                             {"histogram", hist},           {"counts", vis.views_per_triangle()}};
  return j;
}

void print_stats(const lfm::Visibility& vis) {
  const lfm::VisibilityStats s = lfm::visibility_stats(vis);
  std::printf("%d views, %d triangles\n", vis.views, vis.triangles);
  std::printf("triangles per view: min %d, mean %.1f, max %d\n", s.min_per_view, s.mean_per_view,
              s.max_per_view);
  std::printf("views per triangle: min %d, mean %.1f, max %d; %d triangles seen by no view\n",
              s.min_per_triangle, s.mean_per_triangle, s.max_per_triangle, s.triangles_unseen);
  std::printf("histogram of views per triangle:\n");
  for (std::size_t i = 0; i < s.histogram_counts.size(); ++i)
    std::printf("  %4d..%-4d views: %d triangles\n", s.histogram_edges[i],
                s.histogram_edges[i + 1] - 1, s.histogram_counts[i]);
  const std::vector<int> pv = vis.triangles_per_view();
  std::printf("triangles per view:");
  for (int v = 0; v < vis.views; ++v) std::printf("%s%d", v % 20 ? " " : "\n  ", pv[v]);
  std::printf("\n");
}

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
          ->check(CLI::PositiveNumber);
      app.add_flag("--json", o->json, "print one JSON object with the counts and time");
      return [o] {
        const lfm::Case c = lfm::read_case(o->case_file);
        lfm::StageTimes times;
        const lfm::PipelineInput in =
            lfm::capture_case(c, o->out, o->threads, lfm::cli::progress_enabled(), &times);
        const int views = static_cast<int>(in.calibration.views.size());
        if (o->json)
          std::cout << nlohmann::json{{"case", c.name}, {"out", o->out}, {"views", views},
                                      {"capture_s", times.capture_s}}
                           .dump()
                    << "\n";
        else
          std::printf("%s: %d views written to %s in %.2f s\n", c.name.c_str(), views,
                      o->out.c_str(), times.capture_s);
        return lfm::cli::kExitOk;
      };
    }};

struct TruthOpts {
  std::string case_file, camera, out;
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
      return [o] {
        const lfm::Case c = lfm::read_case(o->case_file);
        const lfm::Scene scene = lfm::make_scene(c);
        const lfm::CameraView view = lfm::find_camera(c, scene.mesh, o->camera);
        lfm::write_truth(scene, view, o->out);
        return lfm::cli::kExitOk;
      };
    }};

struct VisOpts {
  std::string input;
  int threads = default_threads();
  bool json = false, no_rays = false;
};
const lfm::cli::Command visibility_cmd{
    "", "visibility", "which views see which triangles (CalcVisibility) and summary counts",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto o = std::make_shared<VisOpts>();
      app.add_option("INPUT", o->input, "capture folder (mesh.obj, calibration.txt) or case file")
          ->required();
      app.add_option("--threads", o->threads, "worker threads")->check(CLI::PositiveNumber);
      app.add_flag("--json", o->json, "print one JSON object");
      app.add_flag("--no-exact-rays", o->no_rays, "skip rule 4b (AABB-tree rays), depth buffer only");
      return [o] {
        const lfm::PipelineInput in = load_input(o->input);
        lfm::VisibilityOptions opt;
        opt.threads = o->threads;
        opt.exact_rays = !o->no_rays;
        opt.progress = lfm::cli::progress_enabled();
        const lfm::Visibility vis = lfm::CalcVisibility(in.mesh, in.frames, in.calibration, opt);
        if (o->json)
          std::cout << stats_json(vis).dump() << "\n";
        else
          print_stats(vis);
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
      app.add_option("--threads", o->threads, "worker threads")->check(CLI::PositiveNumber);
      app.add_option("--out", o->out, "capture folder to write and keep (default: a temporary one)");
      app.add_flag("--json", o->json, "print one JSON object");
      return [o] {
        const lfm::Case c = lfm::read_case(o->case_file);
        const bool temporary = o->out.empty();
        const fs::path dir = temporary ? fs::temp_directory_path() /
                                             ("lfm_bench_capture_" + std::to_string(::getpid()))
                                       : fs::path(o->out);
        lfm::StageTimes times;
        const lfm::PipelineInput in =
            lfm::capture_case(c, dir, o->threads, lfm::cli::progress_enabled(), &times);
        const auto t0 = std::chrono::steady_clock::now();
        lfm::VisibilityOptions opt;
        opt.threads = o->threads;
        opt.progress = lfm::cli::progress_enabled();
        const lfm::Visibility vis = lfm::CalcVisibility(in.mesh, in.frames, in.calibration, opt);
        const double vis_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (temporary) {
          std::error_code ec;
          fs::remove_all(dir, ec);
        }
        const lfm::VisibilityStats s = lfm::visibility_stats(vis);
        const double peak = peak_rss_mb();
        if (o->json) {
          std::cout << nlohmann::json{{"case", c.name},
                                      {"views", static_cast<int>(in.calibration.views.size())},
                                      {"triangles", vis.triangles},
                                      {"width", c.rig.width},
                                      {"height", c.rig.height},
                                      {"threads", o->threads},
                                      {"capture_s", times.capture_s},
                                      {"visibility_s", vis_s},
                                      {"peak_mb", peak},
                                      {"mean_views_per_triangle", s.mean_per_triangle},
                                      {"mean_triangles_per_view", s.mean_per_view}}
                           .dump()
                    << "\n";
        } else {
          std::printf("%s: %d views %dx%d, %d triangles, %d threads\n", c.name.c_str(), static_cast<int>(in.calibration.views.size()),
                      c.rig.width, c.rig.height, vis.triangles, o->threads);
          std::printf("capture_s %.3f\nvisibility_s %.3f\npeak_mb %.1f\n", times.capture_s, vis_s, peak);
        }
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
