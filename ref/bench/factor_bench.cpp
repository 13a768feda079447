// The factorization benchmark (see factor_bench.h).
#include "ref/bench/factor_bench.h"

#include "ref/factorization/factorization.h"
#include "ref/studies/stability.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>

namespace lfm::factor {

namespace {

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// The 1% margin for NMF against the Eckart-Young bound.
constexpr double kNmfMargin = 1.01;

}  // namespace

std::vector<FactorBenchRun> run_factor_bench(const FactorBenchOptions& opts) {
  std::vector<FactorBenchRun> runs;
  const int reps = std::max(1, opts.repetitions);
  for (auto [rows, cols] : opts.sizes) {
    const Eigen::MatrixXd a = nonneg_low_rank(rows, cols, 4, 0.05, 0xbe9c4000ULL + rows + cols);
    for (int k : opts.ranks) {
      const double bound = eckart_young_bound(a, k);
      std::vector<FactorOptions> methods = stability_methods();
      methods.erase(std::remove_if(methods.begin(), methods.end(),
                                   [](const FactorOptions& o) {
                                     return o.method == Method::nmf && o.nmf_algo == NmfAlgo::mu;
                                   }),
                    methods.end());
      double dense_seconds = 0, fast_seconds = 0;
      for (FactorOptions o : methods) {
        o.rank = k;
        o.compute_bound = false;
        FactorBenchRun run;
        run.method = std::string(to_string(o.method));
        run.solver = o.method == Method::svd   ? std::string(to_string(o.solver))
                     : o.method == Method::nmf ? std::string(to_string(o.nmf_algo))
                                               : "power";
        run.rows = rows;
        run.cols = cols;
        run.rank = k;
        run.bound = bound;
        if (opts.progress)
          opts.progress("bench factor: " + std::to_string(rows) + "x" + std::to_string(cols) +
                        " K=" + std::to_string(k) + " " + run.method + "/" + run.solver);
        std::vector<double> times;
        Factorization f;
        for (int r = 0; r < reps; ++r) {
          const double t0 = now_seconds();
          f = factorize(a, o);
          times.push_back(now_seconds() - t0);
        }
        std::sort(times.begin(), times.end());
        run.seconds = times[times.size() / 2];
        run.gflops = run.seconds > 0 ? f.diag.flops / run.seconds / 1e9 : 0;
        run.rel_error = f.diag.rel_error;
        run.iterations = f.diag.iterations;
        run.converged = f.diag.converged;
        run.fallback = f.diag.fallback;
        if (o.method == Method::svd && o.solver == SvdSolver::dense) dense_seconds = run.seconds;
        if (o.method == Method::svd && o.solver == SvdSolver::fast) fast_seconds = run.seconds;
        if (o.method == Method::nmf) {
          // A traced run: the time at which the (cheap) error estimate first reaches 1%.
          double t0 = 0, hit = -1;
          o.trace = [&](const TraceStep& s) {
            if (hit < 0 && s.kind != TraceStep::Kind::note &&
                (s.kind == TraceStep::Kind::nmf_step || s.kind == TraceStep::Kind::nmf_init) &&
                s.rel_error <= kNmfMargin * bound)
              hit = now_seconds() - t0;
          };
          t0 = now_seconds();
          factorize(a, o);
          run.seconds_to_1pct = hit;
          if (hit >= 0 && fast_seconds > 0) run.ratio_1pct_to_fast_svd = hit / fast_seconds;
        }
        runs.push_back(std::move(run));
      }
      for (FactorBenchRun& r : runs)
        if (r.rows == rows && r.cols == cols && r.rank == k && r.seconds > 0)
          r.ratio_to_dense = dense_seconds / r.seconds;
    }
  }
  return runs;
}

nlohmann::json factor_bench_json(const std::vector<FactorBenchRun>& runs, int repetitions) {
  using nlohmann::json;
  json arr = json::array();
  for (const FactorBenchRun& r : runs) {
    json j = {{"method", r.method}, {"solver", r.solver}, {"rows", r.rows},
              {"cols", r.cols}, {"rank", r.rank}, {"seconds", r.seconds},
              {"gflops", r.gflops}, {"ratio_to_dense", r.ratio_to_dense},
              {"rel_error", r.rel_error}, {"bound", r.bound},
              {"iterations", r.iterations}, {"converged", r.converged},
              {"fallback", r.fallback}};
    if (r.method == "nmf") {
      j["seconds_to_1pct"] = r.seconds_to_1pct;
      j["ratio_1pct_to_fast_svd"] = r.ratio_1pct_to_fast_svd;
    }
    arr.push_back(std::move(j));
  }
  return {{"bench", "factor"}, {"repetitions", repetitions}, {"runs", std::move(arr)}};
}

Chart factor_bench_chart(const std::vector<FactorBenchRun>& runs) {
  Chart c;
  c.title = "lfm bench factor: relative error against time (median of repetitions)";
  std::vector<std::pair<int, int>> sizes;
  for (const FactorBenchRun& r : runs)
    if (std::find(sizes.begin(), sizes.end(), std::make_pair(r.rows, r.cols)) == sizes.end())
      sizes.emplace_back(r.rows, r.cols);
  for (const auto& [rows, cols] : sizes) {
    ChartPanel panel{std::to_string(rows) + " x " + std::to_string(cols), "seconds (log)",
                     "relative error", true, false, {}};
    for (const FactorBenchRun& r : runs)
      if (r.rows == rows && r.cols == cols)
        series_named(panel, r.method + "/" + r.solver)
            .points.push_back({std::max(r.seconds, 1e-9), r.rel_error, "K=" + std::to_string(r.rank)});
    c.panels.push_back(panel);
  }
  return c;
}

}  // namespace lfm::factor
