// lfm process / bench process: the whole pipeline from a case or capture to a bundle
// (ref/pipeline/pipeline.h process; the benchmark is ref/bench/pipeline_bench.h's).
#include "ref/base/json_text.h"
#include "ref/base/progress.h"
#include "ref/bench/pipeline_bench.h"
#include "ref/bench/timing.h"
#include "ref/bundle/bundle.h"
#include "ref/bundle/compress.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/factorization/adaptive_rank.h"
#include "ref/pipeline/pipeline.h"
#include "ref/resampling/resampling.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using lfm::bench::peak_rss_mb;
using lfm::cli::default_threads;

struct ProcessArgs {
  std::string input, out, capture_dir, method = lfm::kProcessMethod, solver = "fast", capture_case, compress;
  double tol = 0, target_error = 0, target_psnr = 0;
  int max_iter = 0, max_rank = lfm::kDefaultMaxRank, align = 1;
  int vq_block = lfm::kVqDefaultBlock, vq_codebook = lfm::kVqDefaultCodebookSize;
  std::vector<int> quant_steps;
  int rank = lfm::kProcessRank, view_res = lfm::kProcessViewResolution, threads = default_threads();
  lfm::ViewInterpolation view_interp = lfm::kProcessViewInterpolation;
  std::vector<int> sizes = lfm::default_size_classes();
  bool triangle_centred = false, no_float = false, json = false, full_manifest = false;
  bool footprint = true;  // --footprint-visibility, --no-footprint-visibility
  double crease_angle = 0, ring_share = 0;
};

void add_common(CLI::App& app, ProcessArgs& a) {
  app.add_option("--method", a.method, "svd, nmf or power")->capture_default_str();
  app.add_option("--rank", a.rank, "K, the number of terms")->check(CLI::Range(1, 16))->capture_default_str();
  auto* te = app.add_option("--target-error", a.target_error,
                            "adaptive rank: per vertex the smallest K whose relative error is at most E");
  auto* tp = app.add_option("--target-psnr", a.target_psnr,
                            "adaptive rank: per vertex the smallest K whose light-field PSNR is at least P dB");
  te->excludes(tp);
  app.add_option("--max-rank", a.max_rank, "adaptive rank: the most terms any vertex gets")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  app.add_option("--tol", a.tol, "stopping tolerance (0: the method's pipeline default)")
      ->check(lfm::cli::number_at_least(0));
  app.add_option("--max-iter", a.max_iter, "iteration cap (0: the method's pipeline default)")
      ->check(lfm::cli::integer_at_least(0));
  app.add_option("--solver", a.solver, "svd solver: fast or dense")->capture_default_str();
  lfm::cli::add_view_res_option(app, a.view_res, "view-map resolution N")
      ->default_str(lfm::view_resolution_name(lfm::kProcessViewResolution));
  lfm::cli::add_view_interp_option(app, a.view_interp, "view interpolation inside the hull");
  app.add_option("--sizes", a.sizes, "triangle size classes, ascending (comma separated)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--compress", a.compress,
                 std::string("store the atlases compressed: ") + lfm::kCompressModes +
                     " (BC1 blocks in KTX files, VQ codes, VQ indices into BC1 blocks, PNG files of rounded "
                     "texels: a version-3 bundle; ref/bundle/README.md)");
  app.add_option("--vq-block", a.vq_block, "VQ block side in texels (1, 2, 4 or 8; vq+bc1: 4)")->capture_default_str();
  app.add_option("--vq-codebook", a.vq_codebook, "VQ codebook size, 1 to 65536 codewords")->capture_default_str();
  lfm::cli::add_quant_steps_option(app, a.quant_steps);
  app.add_flag("--full-manifest", a.full_manifest,
               "a compressed bundle's manifest as full JSON text (default: the compact manifest, its arrays in "
               "manifest_arrays.bin; ref/bundle/README.md), as lfm compress --full-manifest writes it");
  app.add_option("--align", a.align,
                 "layout grain of view tiles and surface blocks: 1 (packed) or 4 (whole BC1 blocks)")
      ->check(CLI::IsMember({1, 4}))
      ->capture_default_str();
  app.add_flag("--triangle-centred", a.triangle_centred, "one matrix per triangle instead of per vertex");
  app.add_flag("--footprint-visibility,!--no-footprint-visibility", a.footprint, "visibility rule 5 (ref/resampling/visibility.h; the default): a small triangle that covers no depth sample is tested at its footprint; --no-footprint-visibility: it is unseen in that view");
  app.add_option("--crease-angle", a.crease_angle,
                 "split vertices along creases above this angle (degrees) before the visibility "
                 "(ref/scene/creases.h; lfm library's 60); 0: the mesh as read")
      ->check(CLI::Range(0.0, 180.0))->capture_default_str();
  app.add_option("--ring-split", a.ring_share,
                 "after the visibility, split vertices whose ring's triangles share fewer than this "
                 "fraction of the views of the least-seen one (ref/resampling/ring_split.h; lfm "
                 "library's 0.5); 0: none")
      ->check(CLI::Range(0.0, 1.0))->capture_default_str();
  app.add_option("--threads", a.threads, "worker threads (outputs do not depend on it)")
      ->check(lfm::cli::kThreadsCheck);
  app.add_flag("--json", a.json, "print one JSON object");
}

lfm::ProcessOptions options_of(const ProcessArgs& a) {
  using lfm::cli::option_value;
  lfm::ProcessOptions o;
  o.resample.sizes = a.sizes;
  o.resample.view_resolution = a.view_res;
  o.resample.view_interpolation = a.view_interp;
  o.resample.partition =
      a.triangle_centred ? lfm::Partition::triangle_centred : lfm::Partition::vertex_centred;
  o.resample.threads = a.threads;
  o.resample.footprint_visibility = a.footprint;
  o.crease_angle_deg = a.crease_angle;
  o.ring_share = a.ring_share;
  o.resample.progress = lfm::stderr_is_terminal();
  option_value("--sizes", [&] { lfm::check_size_classes(o.resample.sizes); return 0; });
  option_value("--view-res", [&] { lfm::check_view_resolution_option(o.resample.view_resolution); return 0; });
  o.factor.method = option_value("--method", [&] { return lfm::factor::parse_method(a.method); });
  o.factor.solver = option_value("--solver", [&] { return lfm::factor::parse_solver(a.solver); });
  o.factor.rank = a.rank;
  if (a.target_error != 0)
    o.rank_target = option_value("--target-error", [&] { return lfm::rank_target_error(a.target_error); });
  if (a.target_psnr != 0)
    o.rank_target = option_value("--target-psnr", [&] { return lfm::rank_target_psnr(a.target_psnr); });
  if (o.rank_target.active()) o.factor.rank = a.max_rank;
  o.factor.tol = a.tol;
  o.factor.max_iter = a.max_iter;
  o.float_atlases = !a.no_float;
  o.capture_case = a.capture_case;
  o.align = a.align;
  o.compress.mode = a.compress;
  o.compress.vq.block = a.vq_block;
  o.compress.vq.codebook_size = a.vq_codebook;
  o.compress.quant_steps = a.quant_steps;
  o.compress.full_manifest = a.full_manifest;
  option_value("--compress", [&] { lfm::check_compress_options(o.compress); return 0; });
  return o;
}

int run_process(const ProcessArgs& a) {
  const lfm::ProcessOptions o = options_of(a);
  const fs::path capture_dir = a.capture_dir.empty() ? lfm::default_capture_dir(a.out) : fs::path(a.capture_dir);
  const lfm::ProcessResult r = lfm::process(a.input, capture_dir, a.out, o);
  const lfm::Bundle& b = r.bundle;
  const lfm::StageTimes& times = r.times;
  if (a.json) {
    json j = lfm::bundle_summary_json(b);
    j["out"] = a.out;
    j["times"] = lfm::stage_times_json(times);
    j["peak_mb"] = peak_rss_mb();
    std::cout << lfm::json_text(j) << "\n";
  } else {
    std::printf("bundle %s: %s, %zu triangles, %d term passes over %lld triangles, "
                "light-field error %.4f, surface atlas %dx%d, view atlas %dx%d\n",
                a.out.c_str(), lfm::bundle_model_text(b).c_str(), b.mesh.triangles.size(),
                lfm::term_pass_count(b), lfm::term_pass_triangles(b), b.factor_rel_error,
                b.surface_atlas_width, b.surface_atlas_height, b.view_atlas_width, b.view_atlas_height);
    std::printf("capture %.1f s, visibility %.1f s, resample %.1f s, factor %.1f s, tile %.1f s, "
                "write %.1f s; total %.1f s, peak %.0f MB\n",
                times.capture_s, times.visibility_s, times.resample_s, times.factor_s, times.tile_s,
                times.write_s, times.total(), peak_rss_mb());
  }
  return lfm::cli::kExitOk;
}

const lfm::cli::Command process_cmd{
    "", "process",
    "run every stage from a case or capture to a bundle (mesh, atlases, pass plan)",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<ProcessArgs>();
      app.add_option("INPUT", a->input, "case file (captured first into --capture-dir) or capture folder "
                                        "(calibration.txt, its photographs, one mesh; see below)")->required();
      app.footer(std::string("INPUT: ") + lfm::kCaptureFolderText);
      app.add_option("--out", a->out, "bundle folder (created, or replaced whole when it holds a "
                                      "bundle; its capture/ is kept)")->required();
      app.add_option("--capture-dir", a->capture_dir, "where a case is captured (default OUT/capture)");
      app.add_flag("--no-float-atlases", a->no_float, "do not write float/*.exr (no render --float)");
      app.add_option("--case", a->capture_case,
                     "with a capture folder: the case whose name, background and render cameras "
                     "the bundle carries (beside the capture's own cameras)");
      add_common(app, *a);
      return [a] {
        if (!a->capture_case.empty() && lfm::is_case_file(a->input))
          throw lfm::cli::UsageError("--case: INPUT is already a case (--case names the case of a capture folder)");
        return run_process(*a);
      };
    }};

const lfm::cli::Command bench_process_cmd{
    "bench", "process",
    "time every stage of the pipeline on a case (default: the bunny, svd K=3); no files kept",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<ProcessArgs>();
      a->input = "cases/bunny.json";
      app.add_option("--case", a->input, "case file")->capture_default_str();
      add_common(app, *a);
      return [a] {
        const json j = lfm::bench::run_process_bench(a->input, options_of(*a));
        if (a->json) std::cout << lfm::json_text(j) << "\n";
        else std::cout << lfm::json_text(j, 2) << "\n";
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
