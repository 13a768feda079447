// lfm sweep: the pipeline over a grid of settings, each scored at the held-out cameras.
#include "raster/atomic_file.h"
#include "ref/base/json_text.h"
#include "ref/base/progress.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/studies/budget_compression.h"
#include "ref/studies/sweep.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

namespace {

struct SweepArgs {
  std::string case_file, out;
  lfm::SweepOptions o;
  std::vector<std::string> sizes;  // one size set per value ("8,16,32,64")
  bool json = false, no_stability = false;
  double recommend = 0;
  CLI::Option* recommend_option = nullptr;  // given: print (and add to --json) a recommendation
};

std::vector<int> parse_size_set(const std::string& s) {
  std::vector<int> out;
  std::stringstream ss(s);
  for (std::string part; std::getline(ss, part, ',');) {
    std::size_t n = 0;
    int v = 0;
    try {
      v = std::stoi(part, &n);
    } catch (const std::exception&) {
      n = 0;
    }
    if (part.empty() || n != part.size())
      throw lfm::cli::UsageError("--sizes '" + s + "': expected comma-separated integers, got '" + part + "'");
    out.push_back(v);
  }
  return out;
}

const lfm::cli::Command sweep_cmd{
    "", "sweep",
    "the pipeline over a grid of methods, ranks or rank targets, view resolutions and size "
    "classes: bytes, frame time and PSNR per setting (sweep.csv, sweep.json)",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<SweepArgs>();
      a->o.threads = lfm::cli::default_threads();
      app.add_option("CASE", a->case_file, "case file")->required();
      app.add_option("--out", a->out, "output folder (sweep.csv, sweep.json, stability.json); "
                                      "rows already in its sweep.csv are kept, not recomputed")->required();
      app.add_option("--methods", a->o.methods, "methods (comma separated)")->delimiter(',')->capture_default_str();
      app.add_option("--ranks", a->o.ranks, "fixed ranks K (comma separated), each 1..16")->delimiter(',')
          ->check(CLI::Range(1, 16))->capture_default_str();
      app.add_option("--target-errors", a->o.target_errors,
                     "adaptive rows: light-field relative error targets, each in (0, 1)")->delimiter(',');
      app.add_option("--target-psnrs", a->o.target_psnrs, "adaptive rows: light-field PSNR targets (dB)")
          ->delimiter(',');
      app.add_option("--max-rank", a->o.max_rank, "the largest rank of an adaptive row")
          ->check(CLI::Range(1, 16))->capture_default_str();
      lfm::cli::add_view_res_option(app, a->o.view_resolutions, "view-map resolutions, comma separated")
          ->default_str(lfm::view_resolution_name(lfm::kProcessViewResolution));
      lfm::cli::add_view_interp_option(app, a->o.view_interpolations,
                                       "view interpolations, comma separated (delaunay, mls; default the pipeline's)")
          ->default_str(std::string(lfm::to_string(lfm::kProcessViewInterpolation)));
      app.add_option("--sizes", a->sizes,
                     "surface size sets, each comma separated (several: space separated); default the pipeline's");
      app.add_option("--compress", a->o.compressions,
                     std::string("atlas compressions, comma separated, each applied to every setting: ") +
                         lfm::kCompressionForms + " (ref/studies/budget_compression.h)")
          ->delimiter(',')->capture_default_str();
      app.add_option("--captured", a->o.captured, "captured cameras scored against their photographs")
          ->check(lfm::cli::integer_at_least(0))->capture_default_str();
      app.add_flag("--keep-bundles", a->o.keep_bundles, "keep every bundle in OUT/bundles/ (default: measured, then removed)");
      app.add_flag("--no-stability", a->no_stability, "do not write OUT/stability.json (the factorization stability map)");
      app.add_option("--threads", a->o.threads, "threads")->check(lfm::cli::kThreadsCheck);
      a->recommend_option =
          app.add_option("--recommend", a->recommend,
                         "after the sweep, the cheapest setting (fewest bundle bytes) whose interior "
                         "PSNR against the like-for-like truth reaches DB dB, or the knee of the "
                         "bytes front when none does; on a finished OUT it recomputes nothing")
              ->type_name("DB")
              ->check(lfm::cli::number_at_least(0));
      app.add_flag("--json", a->json, "print one JSON object (sweep.json's; with --recommend, plus "
                                      "\"recommendation\") on stdout");
      return [a] {
        if (!a->sizes.empty()) {
          a->o.size_sets.clear();
          for (const std::string& s : a->sizes) a->o.size_sets.push_back(parse_size_set(s));
        }
        a->o.stability = !a->no_stability;
        a->o.progress = lfm::stderr_is_terminal();
        try {
          lfm::check_sweep_options(a->o);
        } catch (const std::invalid_argument& e) {
          throw lfm::cli::UsageError(e.what());
        }
        lfm::lock_output_folder(a->out);  // a second run into the same --out refuses
        const lfm::SweepResult r = lfm::run_sweep(a->case_file, a->o, a->out);
        const bool recommend = a->recommend_option->count() > 0;
        if (a->json) {
          nlohmann::json j = lfm::sweep_json(r);
          if (recommend) j["recommendation"] = lfm::recommendation_json(r.rows, lfm::recommend_setting(r.rows, a->recommend));
          std::cout << lfm::json_text(j) << "\n";
          return lfm::cli::kExitOk;
        }
        std::printf("%s: %zu settings (%d computed, %d kept from %s/sweep.csv) in %.1f s\n", r.case_name.c_str(),
                    r.rows.size(), r.computed, r.reused, a->out.c_str(), r.seconds);
        std::printf("  %-26s %10s %6s %11s %9s %8s %8s %8s %8s %8s %9s %9s\n", "setting", "bytes", "passes",
                    "fragments", "frame ms", "all", "interior", "band", "highl", "photo", "LF err", "EY bound");
        for (const lfm::SweepRow& row : r.rows)
          std::printf("  %-26s %10lld %6d %11.0f %9.2f %8.2f %8.2f %8.2f %8.2f %8.2f %9.5f %9s\n",
                      row.setting.label().c_str(), row.bundle_bytes, row.term_passes, row.fragments_per_frame,
                      row.frame_ms, row.psnr_all, row.psnr_interior, row.psnr_band, row.psnr_highlights,
                      row.psnr_captured, row.rel_error,
                      row.ey_bound >= 0 ? std::to_string(row.ey_bound).substr(0, 8).c_str() : "-");
        std::fputs(lfm::pareto_text(r.rows, lfm::SweepCost::bytes).c_str(), stdout);
        std::fputs(lfm::pareto_text(r.rows, lfm::SweepCost::frame_time).c_str(), stdout);
        if (recommend)
          std::fputs(lfm::recommendation_text(r.rows, lfm::recommend_setting(r.rows, a->recommend)).c_str(), stdout);
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
