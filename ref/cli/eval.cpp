// lfm eval: PSNR of the whole pipeline against ground truth at held-out cameras.
#include "raster/profile.h"
#include "ref/base/chart.h"
#include "ref/base/progress.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/factorization/factorization.h"
#include "ref/resampling/resampling.h"
#include "ref/tools/eval.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <memory>

namespace {

using nlohmann::json;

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
      a->o.threads = lfm::cli::default_threads();
      app.add_option("CASE", a->case_file, "case file")->required();
      app.add_option("--methods", a->o.methods, "methods (comma separated)")->delimiter(',')->capture_default_str();
      app.add_option("--ranks", a->o.ranks, "ranks K (comma separated), each 1..16")->delimiter(',')
          ->check(CLI::Range(1, 16))->capture_default_str();
      app.add_option("--profile", a->o.profile, "rasterizer profile")->capture_default_str();
      app.add_option("--view-res", a->o.view_resolution, "view-map resolution: 8, 16 or 32 (0: the pipeline's default)")
          ->check(lfm::cli::integer_at_least(0));
      app.add_flag("--no-seams", a->no_seams, "skip the triangle-centred seam comparison");
      app.add_flag("--no-float", a->no_float, "skip the float (unquantized) renders");
      app.add_option("--threads", a->o.threads, "threads")->check(lfm::cli::kThreadsCheck);
      app.add_flag("--json", a->json, "print one JSON object");
      app.add_option("--chart", a->chart,
                     "also draw PSNR against factorization time and against passes (SVG, gnuplot)");
      return [a] {
        a->o.seams = !a->no_seams;
        a->o.with_float = !a->no_float;
        a->o.progress = lfm::stderr_is_terminal();
        for (const std::string& m : a->o.methods)
          lfm::cli::option_value("--methods", [&] { return lfm::factor::parse_method(m); });
        lfm::cli::option_value("--profile", [&] { return lfm::raster::parse_profile(a->o.profile); });
        if (a->o.view_resolution != 0)
          lfm::cli::option_value("--view-res", [&] { lfm::check_view_resolution(a->o.view_resolution); return 0; });
        const lfm::EvalReport r = lfm::evaluate_case(a->case_file, a->o);
        const json j = lfm::eval_report_json(r, a->o);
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
        if (!a->chart.empty()) lfm::write_chart_svg(lfm::eval_chart(r, a->o.profile), a->chart);
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
