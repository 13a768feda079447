// lfm eval: PSNR of the whole pipeline against ground truth at held-out cameras.
#include "raster/profile.h"
#include "ref/base/chart.h"
#include "ref/base/json_text.h"
#include "ref/base/progress.h"
#include "ref/bundle/compress.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/factorization/factorization.h"
#include "ref/resampling/resampling.h"
#include "ref/studies/budget_compression.h"
#include "ref/studies/eval.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <memory>
#include <tuple>

namespace {

using nlohmann::json;

struct EvalArgs {
  std::string case_file;
  lfm::EvalOptions o;
  bool no_seams = false, no_float = false, json = false, budget = false, triangle_centred = false;
  std::string chart, photo_size;
};

// One budget table: a row per stage, PSNR after it and its cost, per region.
void print_budget(const std::vector<lfm::BudgetRow>& rows, const std::string& title) {
  std::printf("\n%s\n", title.c_str());
  std::printf("  %-14s %-52s", "stage", "");
  for (int k = 0; k < lfm::kRegionCount; ++k)
    std::printf(" %17s", std::string(lfm::to_string(static_cast<lfm::Region>(k))).c_str());
  std::printf("\n  %-14s %-52s", "", "");
  for (int k = 0; k < lfm::kRegionCount; ++k) std::printf(" %8s %8s", "dB", "cost");
  std::printf("\n");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    std::printf("  %-14s %-52s", rows[i].stage.c_str(), rows[i].detail.c_str());
    for (int k = 0; k < lfm::kRegionCount; ++k) {
      if (i == 0) std::printf(" %8.2f %8s", rows[i].psnr.db[k], "");
      else std::printf(" %8.2f %8.2f", rows[i].psnr.db[k], rows[i].cost_db[k]);
    }
    std::printf("\n");
  }
  std::printf("  %-14s %-52s", "total", "photographs -> frame");
  for (int k = 0; k < lfm::kRegionCount; ++k) {
    double sum = 0;
    for (std::size_t i = 1; i < rows.size(); ++i) sum += rows[i].cost_db[k];
    std::printf(" %8s %8.2f", "", sum);
  }
  std::printf("\n  pixels %-59s", "");
  for (int k = 0; k < lfm::kRegionCount; ++k) std::printf(" %17lld", rows.back().psnr.pixels[k]);
  std::printf("\n");
}

const lfm::cli::Command eval_cmd{
    "", "eval",
    "PSNR against ground truth at the case's held-out cameras, per method and rank",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<EvalArgs>();
      a->o.threads = lfm::cli::default_threads();
      app.add_option("CASE", a->case_file, "case file")->required();
      app.add_option("--methods", a->o.methods, "methods (comma separated)")->delimiter(',')->capture_default_str();
      app.add_option("--ranks", a->o.ranks, "ranks K (comma separated), each 1..16")->delimiter(',')
          ->check(CLI::Range(1, 16))->capture_default_str();
      app.add_option("--profile", a->o.profile, "rasterizer profile")->capture_default_str();
      lfm::cli::add_view_res_option(app, a->o.view_resolution, "view-map resolution, default the pipeline's");
      lfm::cli::add_view_interp_option(app, a->o.view_interpolation, "view interpolation, default the pipeline's");
      app.add_option("--sizes", a->o.sizes, "surface size classes (comma separated; default the pipeline's)")
          ->delimiter(',');
      app.add_option("--photo-size", a->photo_size, "photograph size WxH (default the case's rig size; held-out cameras keep theirs)");
      app.add_option("--captured", a->o.captured, "captured cameras scored against their photographs")
          ->check(lfm::cli::integer_at_least(0))->capture_default_str();
      app.add_flag("--budget", a->budget,
                   "print the error budget: PSNR after each stage and what each stage costs, per region");
      app.add_flag("--triangle-centred", a->triangle_centred,
                   "runs, ceiling and budget on the triangle-centred partition (one matrix per "
                   "triangle) instead of the vertex-centred one");
      app.add_option("--crease-angle", a->o.crease_angle_deg,
                     "split vertices along creases above this angle (degrees) before resampling "
                     "(lfm library's default, ref/scene/creases.h); 0: the mesh as read")
          ->check(CLI::Range(0.0, 180.0))->capture_default_str();
      app.add_option("--ring-split", a->o.ring_share,
                     "after the visibility, split vertices whose ring's triangles share fewer than this "
                     "fraction of the views of the least-seen one (lfm library's default 0.5, "
                     "ref/resampling/ring_split.h); 0: none")
          ->check(CLI::Range(0.0, 1.0))->capture_default_str();
      app.add_flag("--footprint-visibility,!--no-footprint-visibility", a->o.footprint_visibility,
                   "visibility rule 5 (ref/resampling/visibility.h; the default): a small triangle that "
                   "covers no depth sample is tested at its footprint; --no-footprint-visibility: it is "
                   "unseen in that view");
      app.add_flag("--no-seams", a->no_seams, "skip the seam comparison with the other partition");
      app.add_flag("--no-float", a->no_float, "skip the float (unquantized) renders");
      app.add_option("--compress", a->o.compress,
                     "evaluate bundles with compressed atlases (lfm process --compress; the budget's 8-bit row then holds the decoded texels)");
      app.add_option("--align", a->o.align, "layout grain of tiles and blocks (lfm process --align): 1 or 4")
          ->check(CLI::IsMember({1, 4}));
      app.add_option("--threads", a->o.threads, "threads")->check(lfm::cli::kThreadsCheck);
      app.add_flag("--json", a->json, "print one JSON object");
      app.add_option("--chart", a->chart,
                     "also draw PSNR against factorization time and against passes (SVG, gnuplot)");
      return [a] {
        a->o.seams = !a->no_seams;
        if (a->triangle_centred) a->o.partition = lfm::Partition::triangle_centred;
        a->o.with_float = !a->no_float;
        if (a->budget && a->no_float)
          throw lfm::cli::UsageError("--budget needs the float renders: leave out --no-float");
        if (!a->photo_size.empty())
          std::tie(a->o.photo_width, a->o.photo_height) = lfm::cli::parse_size(a->photo_size, "--photo-size");
        if (!a->o.sizes.empty())
          lfm::cli::option_value("--sizes", [&] { lfm::check_size_classes(a->o.sizes); return 0; });
        a->o.progress = lfm::stderr_is_terminal();
        for (const std::string& m : a->o.methods)
          lfm::cli::option_value("--methods", [&] { return lfm::factor::parse_method(m); });
        lfm::cli::option_value("--profile", [&] { return lfm::raster::parse_profile(a->o.profile); });
        lfm::cli::option_value("--compress", [&] { lfm::check_compress_mode(a->o.compress); return 0; });
        if (a->o.view_resolution != 0)
          lfm::cli::option_value("--view-res", [&] { lfm::check_view_resolution_option(a->o.view_resolution); return 0; });
        // The budget's compression rows (ref/studies/budget_compression.h): each run's bundle
        // compressed as vq, bc1, vq+bc1, quant and pack and scored by eval's own scorer. They are
        // alternatives after rasterization, not stages: printed below the total, left out of
        // it, of the chart and of the costliest stage. A run already compressed has none.
        std::vector<lfm::Bundle> kept;
        std::vector<std::vector<lfm::CompressionRow>> compression;
        if (a->budget && !a->json && a->o.compress.empty()) {
          a->o.on_bundle = [&kept](const lfm::Bundle& b, const lfm::StageTimes&) {
            kept.push_back(b);
            for (lfm::BundleTerm& t : kept.back().terms)  // the float values: not compressed
              for (int s = 0; s < 2; ++s)
                for (lfm::Atlas* x : {&t.surface[s], &t.view[s]}) x->values.clear();
          };
          a->o.after_runs = [&](const lfm::EvalContext& cx) {
            for (const lfm::Bundle& b : kept)
              compression.push_back(lfm::compression_rows(
                  b, [&](const lfm::Bundle& c) { return cx.score(c).like; }, a->o.threads));
            kept.clear();
          };
        }
        const lfm::EvalReport r = lfm::evaluate_case(a->case_file, a->o);
        const json j = lfm::eval_report_json(r, a->o);
        if (a->json) {
          std::cout << lfm::json_text(j) << "\n";
        } else {
          std::printf("%s: PSNR (dB) at %zu held-out cameras (%s profile), view maps %s, "
                      "%s view interpolation, photographs %dx%d; 'like': against the pixel-centre truth, 'photo': at %zu "
                      "captured cameras against their photographs\n",
                      r.case_name.c_str(), r.cameras.size(), a->o.profile.c_str(),
                      lfm::view_resolution_label(r.view_resolution).c_str(), std::string(lfm::to_string(r.view_interpolation)).c_str(), r.photo_width, r.photo_height, r.captured_cameras.size());
          std::printf("  %-6s %-16s %3s %7s %7s %7s %7s %7s %7s %7s %7s %8s %6s\n", "method",
                      "partition", "K", "truth", "float", "like", "inter", "band", "highl", "flt-in",
                      "photo", "LF err", "passes");
          for (const auto& run : r.runs)
            std::printf("  %-6s %-16s %3d %7.2f %7.2f %7.2f %7.2f %7.2f %7.2f %7.2f %7.2f %8.4f %6d\n",
                        run.method.c_str(), run.partition.c_str(), run.rank, run.psnr_db,
                        run.psnr_float_db, run.like[lfm::Region::all], run.like[lfm::Region::interior],
                        run.like[lfm::Region::band], run.like[lfm::Region::highlights],
                        run.float_like[lfm::Region::interior], run.captured[lfm::Region::all],
                        run.factor_rel_error, run.term_passes);
          std::printf("  ceiling (%s, no factorization): like %.2f, interior %.2f, band %.2f, highlights "
                      "%.2f; photographs against the like-for-like truth: %.2f\n",
                      r.partition.c_str(), r.ceiling[lfm::Region::all], r.ceiling[lfm::Region::interior],
                      r.ceiling[lfm::Region::band], r.ceiling[lfm::Region::highlights],
                      r.photographs[lfm::Region::all]);
          if (r.ring_share > 0)
            std::printf("  ring split (%g of the least-seen face's views): %zu of the rings share fewer, "
                        "%zu vertices split into %zu more; %d vertices\n",
                        r.ring_share, r.ring_split.rings_poor, r.ring_split.vertices_split,
                        r.ring_split.vertices_added, r.vertices);
          if (r.triangles_unseen > 0) {
            std::printf("  unseen surface: %d triangles no view saw, %lld pixels of the frames; there "
                        "the ceiling %.2f dB", r.triangles_unseen, r.unseen_pixels, r.ceiling_unseen_db);
            for (const auto& run : r.runs)
              if (run.partition == r.partition)
                std::printf(", %s K=%d %.2f dB", run.method.c_str(), run.rank, run.unseen_db);
            std::printf("\n");
          }
          for (const auto& s : r.seams)
            std::printf("  seams %-16s %s K=%d: jump error across edges %.3f (%lld pairs), inside "
                        "triangles %.3f (%lld pairs)\n",
                        s.partition.c_str(), s.method.c_str(), s.rank, s.seam_rmse, s.seam_pairs,
                        s.interior_rmse, s.interior_pairs);
        }
        std::vector<std::vector<lfm::BudgetRow>> budgets;
        std::vector<std::string> names;
        if (a->budget)
          for (const auto& run : r.runs)
            if (run.partition == r.partition) {
              budgets.push_back(lfm::eval_budget(r, run, a->o.profile));
              names.push_back(run.method + " K=" + std::to_string(run.rank));
              if (a->json) continue;
              print_budget(budgets.back(), "budget of " + names.back() +
                                               " (PSNR against the like-for-like truth after each stage; "
                                               "cost: the drop from the row before)");
              if (compression.size() < budgets.size()) continue;
              std::vector<lfm::BudgetRow> alt = {budgets.back().back()};
              lfm::append_compression_rows(alt, compression[budgets.size() - 1]);
              std::printf("  compressed (each instead of the rasterization row's atlases; cost: the drop from it)\n");
              for (std::size_t i = 1; i < alt.size(); ++i) {
                std::printf("  %-14s %-52s", alt[i].stage.c_str(), alt[i].detail.c_str());
                for (int k = 0; k < lfm::kRegionCount; ++k) std::printf(" %8.2f %8.2f", alt[i].psnr.db[k], alt[i].cost_db[k]);
                std::printf("\n");
              }
            }
        // Drawn after the results are out, so a chart that cannot be drawn loses nothing.
        if (!a->chart.empty())
          lfm::write_chart_svg(a->budget ? lfm::budget_chart(r, budgets, names) : lfm::eval_chart(r, a->o.profile),
                               a->chart);
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
