// lfm resample / check / bench resample: the resampling stage, its checker and its benchmark.
// Thin: parsing and printing; the stage lives in ref/resampling/resampling.cpp and its
// neighbours, the benchmark in ref/bench/pipeline_bench.h.
#include "raster/atomic_file.h"
#include "ref/base/json_text.h"
#include "ref/base/progress.h"
#include "ref/bench/pipeline_bench.h"
#include "ref/bench/timing.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/pipeline/pipeline.h"
#include "ref/resampling/check.h"
#include "ref/resampling/resample_io.h"
#include "ref/resampling/resampling.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using lfm::bench::peak_rss_mb;
using lfm::bench::seconds_since;
using lfm::cli::default_threads;

struct ResampleArgs {
  std::string input, out;
  int view_res = lfm::kProcessViewResolution;  // the pipeline's (pipeline.h), as lfm process
  lfm::ViewInterpolation view_interp = lfm::kProcessViewInterpolation;
  std::vector<int> sizes = lfm::default_size_classes();
  bool triangle_centred = false, keep = false, json = false;
  bool footprint = true;  // --footprint-visibility, --no-footprint-visibility
  int threads = default_threads();
};

lfm::ResampleOptions options_of(const ResampleArgs& a) {
  lfm::ResampleOptions o = lfm::pipeline_resample_options();
  o.sizes = a.sizes;
  o.view_resolution = a.view_res;
  o.view_interpolation = a.view_interp;
  o.partition = a.triangle_centred ? lfm::Partition::triangle_centred : lfm::Partition::vertex_centred;
  o.threads = a.threads;
  o.footprint_visibility = a.footprint;
  o.progress = lfm::stderr_is_terminal();
  lfm::cli::option_value("--sizes", [&] { lfm::check_size_classes(o.sizes); return 0; });
  lfm::cli::option_value("--view-res", [&] { lfm::check_view_resolution_option(o.view_resolution); return 0; });
  return o;
}

int run_resample(const ResampleArgs& a) {
  const lfm::ResampleOptions opt = options_of(a);
  lfm::lock_output_folder(a.out);  // a second run into the same --out refuses
  lfm::StageTimes timing;
  const lfm::PipelineInput in =
      lfm::read_input(a.input, lfm::default_capture_dir(a.out), a.threads, opt.progress, &timing);
  const fs::path capture_dir = in.capture_dir;
  const lfm::ResampledLightField lf = lfm::resample_input(in, opt, &timing);
  const auto t0 = std::chrono::steady_clock::now();
  lfm::write_resample_outputs(lf, a.out, a.keep, a.threads);
  const double write_s = seconds_since(t0);
  const lfm::ResampleDiagnostics& d = lf.diag;
  if (a.json) {
    json j = json::parse(lfm::diagnostics_json(lf, a.keep));
    j["out"] = a.out;
    j["capture"] = capture_dir.string();
    j["timing"] = {{"capture_s", timing.capture_s}, {"load_s", timing.load_s},
                   {"visibility_s", timing.visibility_s}, {"resample_s", timing.resample_s},
                   {"texture_s", d.texture_seconds}, {"view_map_s", d.view_map_seconds},
                   {"write_s", write_s}};
    j["peak_mb"] = peak_rss_mb();
    std::cout << lfm::json_text(j) << "\n";
  } else {
    std::printf("resampled %d triangles x %d views (%zu texels, %zu samples) into %s\n",
                d.triangles, d.views, d.texels, d.samples, a.out.c_str());
    std::printf("size classes:");
    for (std::size_t k = 0; k < lf.sizes.size(); ++k)
      std::printf(" %d: %d", lf.sizes[k], d.size_class_counts[k]);
    std::printf("; %d triangles seen by no view\n", d.triangles_unseen);
    std::printf("%zu view maps (%s), %s, %s interpolation: %d delaunay, %d single_view, %d two_views, "
                "%d collinear, %d no_views; views per map min %d mean %.1f max %d\n",
                lf.view_maps.size(), a.triangle_centred ? "per triangle" : "per vertex",
                (lf.view_resolution == lfm::kViewResolutionAuto ? std::string("N chosen per map")
                                                                 : lfm::view_resolution_label(lf.view_resolution)).c_str(),
                std::string(lfm::to_string(lf.view_interpolation)).c_str(), d.fallbacks(lfm::ViewMapFallback::delaunay),
                d.fallbacks(lfm::ViewMapFallback::single_view), d.fallbacks(lfm::ViewMapFallback::two_views),
                d.fallbacks(lfm::ViewMapFallback::collinear), d.fallbacks(lfm::ViewMapFallback::no_views),
                d.views_per_map_min, d.views_per_map_mean, d.views_per_map_max);
    std::printf("visibility %.2f s, resampling %.2f s, writing %.2f s, peak %.0f MB\n",
                timing.visibility_s, timing.resample_s, write_s, peak_rss_mb());
  }
  return lfm::cli::kExitOk;
}

const lfm::cli::Command resample_cmd{
    "", "resample",
    "resample a capture (or a case, captured first) into normalized triangles and view maps",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<ResampleArgs>();
      app.add_option("INPUT", a->input, "capture folder (calibration.txt, its photographs, one mesh; see "
                                        "below) or case file (captured first into OUT/capture)")
          ->required();
      app.footer(std::string("INPUT: ") + lfm::kCaptureFolderText);
      app.add_option("--out", a->out, "output folder (created; a case is captured into OUT/capture)")
          ->required();
      lfm::cli::add_view_res_option(app, a->view_res, "view-map resolution N")
          ->default_str(lfm::view_resolution_name(lfm::kProcessViewResolution));
      lfm::cli::add_view_interp_option(app, a->view_interp, "view interpolation inside the hull");
      app.add_option("--sizes", a->sizes, "triangle size classes, ascending (comma separated)")
          ->delimiter(',')
          ->capture_default_str();
      app.add_flag("--triangle-centred", a->triangle_centred,
                   "one matrix per triangle (unweighted) instead of per vertex");
      app.add_flag("--footprint-visibility,!--no-footprint-visibility", a->footprint, "visibility rule 5 (ref/resampling/visibility.h; the default): a small triangle that covers no depth sample is tested at its footprint; --no-footprint-visibility: it is unseen in that view");
      app.add_flag("--keep-intermediate", a->keep,
                   "also write every texture and matrix as .lfmat files (textures/, matrices/)");
      app.add_option("--threads", a->threads, "worker threads (outputs do not depend on it)")
          ->check(lfm::cli::kThreadsCheck);
      app.add_flag("--json", a->json, "print one JSON object (diagnostics and timings)");
      return [a] { return run_resample(*a); };
    }};

struct CheckArgs {
  std::string dir;
  bool json = false;
  int threads = default_threads();
};

const lfm::cli::Command check_cmd{
    "", "check", "CheckResampling: validate a resampling output folder (exit 0 every check holds, 1 one "
    "fails, 3 no such folder)",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<CheckArgs>();
      app.add_option("DIR", a->dir, "folder written by lfm resample")->required();
      app.add_option("--threads", a->threads, "worker threads")->check(lfm::cli::kThreadsCheck);
      app.add_flag("--json", a->json, "print one JSON object");
      return [a] {
        // No folder, or one without the two files every resampling writes, is an input that is
        // missing (exit 3), not an output that failed its checks (exit 1).
        const std::filesystem::path dir = a->dir;
        if (!std::filesystem::is_directory(dir))
          throw std::runtime_error(a->dir + ": no such folder (give the --out folder of lfm resample)");
        for (const char* file : {lfm::kResampledFile, lfm::kDiagnosticsFile})
          if (!std::filesystem::exists(dir / file))
            throw std::runtime_error((dir / file).string() + " is missing: " + a->dir +
                                     " is not a folder lfm resample finished (rerun lfm resample --out " +
                                     a->dir + ")");
        lfm::CheckOptions o;
        o.threads = a->threads;
        const lfm::CheckReport r = lfm::CheckResampling(a->dir, o);
        if (a->json) {
          std::cout << lfm::json_text(lfm::check_report_json(a->dir, r)) << "\n";
        } else {
          std::printf("%s: %s\n", a->dir.c_str(), r.summary().c_str());
        }
        return r.ok ? lfm::cli::kExitOk : lfm::cli::kExitFailure;
      };
    }};

struct BenchArgs {
  std::string case_file = std::string(LFM_SOURCE_DIR) + "/cases/bunny.json";
  int threads = default_threads();
  bool json = false, no_subdivided = false;
  std::vector<int> sizes = lfm::default_size_classes();
  int view_res = lfm::kProcessViewResolution;  // the pipeline's (pipeline.h), as lfm process
  lfm::ViewInterpolation view_interp = lfm::kProcessViewInterpolation;
};

const lfm::cli::Command bench_resample_cmd{
    "bench", "resample",
    "time resampling (and assembling every matrix) on the bunny and on a subdivided bunny",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<BenchArgs>();
      app.add_option("--case", a->case_file, "case file")->capture_default_str();
      app.add_option("--threads", a->threads, "worker threads")->check(lfm::cli::kThreadsCheck);
      app.add_flag("--no-subdivided", a->no_subdivided, "skip the subdivided mesh");
      app.add_option("--sizes", a->sizes,
                     "size classes (one class, e.g. 8, fixes texels per triangle: then cost ~ "
                     "triangles x views)")
          ->delimiter(',')
          ->capture_default_str();
      lfm::cli::add_view_res_option(app, a->view_res, "view-map resolution N")
          ->default_str(lfm::view_resolution_name(lfm::kProcessViewResolution));
      lfm::cli::add_view_interp_option(app, a->view_interp, "view interpolation inside the hull");
      app.add_flag("--json", a->json, "print one JSON object with `runs`");
      return [a] {
        lfm::cli::option_value("--sizes", [&] { lfm::check_size_classes(a->sizes); return 0; });
        lfm::cli::option_value("--view-res", [&] { lfm::check_view_resolution_option(a->view_res); return 0; });
        lfm::bench::ResampleBenchOptions o;
        o.case_file = a->case_file;
        o.threads = a->threads;
        o.subdivided = !a->no_subdivided;
        o.sizes = a->sizes;
        o.view_resolution = a->view_res;
        o.view_interpolation = a->view_interp;
        o.progress = lfm::stderr_is_terminal();
        const json j = lfm::bench::run_resample_bench(o);
        if (a->json) {
          std::cout << lfm::json_text(j) << "\n";
        } else {
          std::printf("%s, %d threads, view maps %s\n", j["case"].get<std::string>().c_str(), a->threads,
                      j["view_resolution"].is_string() ? "per vertex"
                                                     : lfm::view_resolution_label(j["view_resolution"].get<int>()).c_str());
          std::printf("%-11s %9s %7s %11s %11s %9s %8s %8s %9s %10s %8s\n", "mesh", "triangles",
                      "views", "tri x view", "samples", "visib_s", "resamp_s", "decomp_s",
                      "ns/tri-vw", "ns/sample", "peak_mb");
          for (const auto& r : j["runs"])
            std::printf("%-11s %9d %7d %11zu %11zu %9.2f %8.2f %8.2f %9.1f %10.2f %8.0f\n",
                        r["mesh"].get<std::string>().c_str(), r["triangles"].get<int>(),
                        r["views"].get<int>(), r["triangle_views"].get<std::size_t>(),
                        r["samples"].get<std::size_t>(), r["visibility_s"].get<double>(),
                        r["resample_s"].get<double>(), r["decomp_s"].get<double>(),
                        r["resample_ns_per_triangle_view"].get<double>(),
                        r["resample_ns_per_sample"].get<double>(), r["peak_mb"].get<double>());
        }
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
