// `lfm bench factor`: time per matrix of each factorization method and solver on light-field
// sized matrices (non-negative rank 4 plus 5% noise, 1000 x 1024 and 1000 x 256), K = 1..4,
// the median of a few repetitions, with GFLOP/s (counted product flops, see FactorDiagnostics
// ::flops) and the ratio to the dense BDCSVD time. Speed lives here, never in timed tests.
#pragma once

#include "ref/base/chart.h"

#include <nlohmann/json_fwd.hpp>

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace lfm::factor {

struct FactorBenchRun {
  std::string method, solver;
  int rows = 0, cols = 0, rank = 0;
  double seconds = 0;           // median over repetitions, one factorization
  double gflops = 0;            // counted flops / seconds / 1e9
  double ratio_to_dense = 0;    // dense BDCSVD seconds (same size and K) / this seconds
  double rel_error = 0, bound = 0;
  int iterations = 0;
  bool converged = false;
  std::string fallback;
  // nmf only: seconds until the error first came within 1% of the bound (-1: never), from a
  // separate traced run; and that time over the fast svd's seconds at the same size and K.
  double seconds_to_1pct = -1;
  double ratio_1pct_to_fast_svd = -1;
};

struct FactorBenchOptions {
  int repetitions = 3;
  std::vector<std::pair<int, int>> sizes = {{1000, 1024}, {1000, 256}};
  std::vector<int> ranks = {1, 2, 3, 4};
  std::function<void(const std::string&)> progress;  // empty: silent
};

std::vector<FactorBenchRun> run_factor_bench(const FactorBenchOptions& opts);

// `lfm bench factor --json`: {"bench": "factor", "repetitions", "runs": [one object per run;
// nmf runs add seconds_to_1pct and ratio_1pct_to_fast_svd]}.
nlohmann::json factor_bench_json(const std::vector<FactorBenchRun>& runs, int repetitions);

// `lfm bench factor --chart`: per matrix size, every method's relative error against its
// seconds, one line per method and solver through the ranks K (an exact method's points lie on
// the Eckart-Young bound, so the lines show mostly what each costs to get there).
Chart factor_bench_chart(const std::vector<FactorBenchRun>& runs);

}  // namespace lfm::factor
