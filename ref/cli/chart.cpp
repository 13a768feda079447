// lfm chart: the charts of a sweep folder (ref/studies/sweep_chart.h).
#include "ref/cli/command.h"
#include "ref/studies/sweep_chart.h"

#include <cstdio>
#include <memory>

namespace {

const lfm::cli::Command chart_cmd{
    "", "chart",
    "the charts of a sweep folder (SVG and PNG through gnuplot): Pareto fronts of frame time and "
    "bytes against PSNR, PSNR against rank, adaptive against fixed rank, the stability map",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto dir = std::make_shared<std::string>();
      app.add_option("DIR", *dir, "a folder lfm sweep wrote (sweep.csv; stability.json if present)")->required();
      return [dir] {
        const lfm::ChartFiles f = lfm::write_sweep_charts(*dir);
        for (const auto& p : f.files) std::printf("wrote %s\n", p.string().c_str());
        std::fputs(lfm::pareto_text(f.rows, lfm::SweepCost::bytes).c_str(), stdout);
        std::fputs(lfm::pareto_text(f.rows, lfm::SweepCost::frame_time).c_str(), stdout);
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
