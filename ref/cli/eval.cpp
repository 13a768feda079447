// lfm eval: PSNR of the whole pipeline against ground truth at held-out cameras.
#include "ref/base/chart.h"
#include "ref/cli/command.h"
#include "ref/tools/eval.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <memory>
#include <thread>

namespace {

using nlohmann::json;

// Accuracy against cost: PSNR of every vertex-centred run against its factorization time and
// against the passes it renders with, one line per method through its ranks.
lfm::Chart eval_chart(const lfm::EvalReport& r, const std::string& profile) {
  lfm::Chart c;
  c.title = "lfm eval " + r.case_name + ": PSNR at " + std::to_string(r.cameras.size()) +
            " held-out cameras (" + profile + " profile)";
  lfm::ChartPanel time{"accuracy against factorization time", "factorization time (s, log)",
                       "PSNR (dB)", true, false, {}};
  lfm::ChartPanel passes{"accuracy against rendering cost", "term passes per frame", "PSNR (dB)",
                         false, false, {}};
  for (const auto& run : r.runs) {
    if (run.partition != "vertex-centred") continue;
    const std::string label = "K=" + std::to_string(run.rank);
    lfm::series_named(time, run.method).points.push_back({std::max(run.factor_s, 1e-6), run.psnr_db, label});
    lfm::series_named(passes, run.method)
        .points.push_back({static_cast<double>(run.term_passes), run.psnr_db, label});
  }
  c.panels = {time, passes};
  return c;
}

struct EvalArgs {
  std::string case_file;
  lfm::EvalOptions o;
  bool no_seams = false, no_float = false, json = false;
  std::string chart;
};

const lfm::cli::Command eval_cmd{
    "", "eval",
    "PSNR against ground truth at the case's held-out cameras, per method and rank",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<EvalArgs>();
      a->o.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
      app.add_option("CASE", a->case_file, "case file")->required();
      app.add_option("--methods", a->o.methods, "methods (comma separated)")->delimiter(',')->capture_default_str();
      app.add_option("--ranks", a->o.ranks, "ranks K (comma separated)")->delimiter(',')->capture_default_str();
      app.add_option("--profile", a->o.profile, "rasterizer profile")->capture_default_str();
      app.add_option("--view-res", a->o.view_resolution, "view-map resolution (0: pipeline default)");
      app.add_flag("--no-seams", a->no_seams, "skip the triangle-centred seam comparison");
      app.add_flag("--no-float", a->no_float, "skip the float (unquantized) renders");
      app.add_option("--threads", a->o.threads, "threads")->check(CLI::PositiveNumber);
      app.add_flag("--json", a->json, "print one JSON object");
      app.add_option("--chart", a->chart,
                     "also draw PSNR against factorization time and against passes (SVG, gnuplot)");
      return [a] {
        a->o.seams = !a->no_seams;
        a->o.with_float = !a->no_float;
        a->o.progress = lfm::cli::progress_enabled();
        const lfm::EvalReport r = lfm::evaluate_case(a->case_file, a->o);
        json runs = json::array();
        for (const auto& run : r.runs) {
          json cams = json::array();
          for (const auto& c : run.cameras) {
            json jc = {{"camera", c.camera}, {"psnr_db", c.psnr_db}, {"counted_pixels", c.counted_pixels}};
            if (a->o.with_float) jc["psnr_float_db"] = c.psnr_float_db;
            cams.push_back(jc);
          }
          json jr = {{"method", run.method},     {"rank", run.rank},
                     {"partition", run.partition}, {"psnr_db", run.psnr_db},
                     {"factor_rel_error", run.factor_rel_error}, {"term_passes", run.term_passes},
                     {"factor_s", run.factor_s}, {"cameras", cams}};
          if (a->o.with_float) jr["psnr_float_db"] = run.psnr_float_db;
          runs.push_back(jr);
        }
        json seams = json::array();
        for (const auto& s : r.seams)
          seams.push_back({{"partition", s.partition}, {"method", s.method}, {"rank", s.rank},
                           {"seam_rmse", s.seam_rmse}, {"interior_rmse", s.interior_rmse},
                           {"seam_pairs", s.seam_pairs}, {"interior_pairs", s.interior_pairs},
                           {"psnr_db", s.psnr_db}});
        const json j = {{"case", r.case_name}, {"cameras", r.cameras}, {"profile", a->o.profile},
                        {"view_resolution", r.view_resolution}, {"capture_s", r.capture_s},
                        {"resample_s", r.resample_s}, {"runs", runs}, {"seams", seams}};
        if (a->json) {
          std::cout << j.dump() << "\n";
        } else {
          std::printf("%s: PSNR against ground truth at %zu held-out cameras (%s profile)\n",
                      r.case_name.c_str(), r.cameras.size(), a->o.profile.c_str());
          std::printf("  %-6s %-16s %4s %9s %9s %8s %7s\n", "method", "partition", "K", "PSNR dB",
                      "float dB", "LF err", "passes");
          for (const auto& run : r.runs)
            std::printf("  %-6s %-16s %4d %9.2f %9.2f %8.4f %7d\n", run.method.c_str(),
                        run.partition.c_str(), run.rank, run.psnr_db, run.psnr_float_db,
                        run.factor_rel_error, run.term_passes);
          for (const auto& s : r.seams)
            std::printf("  seams %-16s %s K=%d: jump error across edges %.3f (%lld pairs), inside "
                        "triangles %.3f (%lld pairs)\n",
                        s.partition.c_str(), s.method.c_str(), s.rank, s.seam_rmse, s.seam_pairs,
                        s.interior_rmse, s.interior_pairs);
        }
        // Drawn after the results are out, so a chart that cannot be drawn loses nothing.
        if (!a->chart.empty()) lfm::write_chart_svg(eval_chart(r, a->o.profile), a->chart);
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
