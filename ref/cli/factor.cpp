// `lfm factor` (one matrix, step by step), `lfm stability` (the stability map) and
// `lfm bench factor`. Thin: parsing and printing only; the methods live in
// ref/factorization/, their JSON in ref/factorization/factor_json.h, the sweep in
// ref/studies/stability.h and the benchmark in ref/bench/factor_bench.h.
#include "ref/base/chart.h"
#include "ref/base/json_text.h"
#include "ref/base/matrix_io.h"
#include "ref/bench/factor_bench.h"
#include "ref/base/progress.h"
#include "ref/cli/cli_util.h"
#include "ref/cli/command.h"
#include "ref/factorization/factor_json.h"
#include "ref/factorization/factorization.h"
#include "ref/resampling/resample_io.h"
#include "ref/studies/stability.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace {

using namespace lfm::factor;
using nlohmann::json;

std::string matrix_text(const Eigen::MatrixXd& m, const std::string& indent = "  ") {
  std::vector<std::string> cells(static_cast<size_t>(m.size()));
  size_t width = 1;
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      std::string s = lfm::format_value(m(i, j));
      width = std::max(width, s.size());
      cells[static_cast<size_t>(i * m.cols() + j)] = std::move(s);
    }
  std::ostringstream os;
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    os << indent;
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      const std::string& s = cells[static_cast<size_t>(i * m.cols() + j)];
      os << (j ? " " : "") << std::string(width - s.size(), ' ') << s;
    }
    os << "\n";
  }
  return os.str();
}

std::string vector_text(const Eigen::VectorXd& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? " " : "") + lfm::format_value(v(i));
  return s + "]";
}

// One trace step, as text for people.
void print_step(const TraceStep& s) {
  switch (s.kind) {
    case TraceStep::Kind::svd_result:
      std::printf("svd: singular values %s\nleft singular vectors U (signs before the sign rule):\n%s"
                  "right singular vectors V:\n%s",
                  vector_text(s.values).c_str(), matrix_text(s.surface).c_str(),
                  matrix_text(s.view).c_str());
      break;
    case TraceStep::Kind::power_step:
      std::printf("power term %d iteration %d: v = %s  rayleigh u^T R v = %s  change %.3g\n",
                  s.term + 1, s.iteration, vector_text(s.vector).c_str(),
                  lfm::format_value(s.rayleigh, 10).c_str(), s.change);
      break;
    case TraceStep::Kind::power_term:
      std::printf("power term %d accepted after %d iterations: sigma = %s; deflated, residual "
                  "relative error %.6g\n",
                  s.term + 1, s.iteration, lfm::format_value(s.rayleigh, 10).c_str(),
                  s.rel_error);
      break;
    case TraceStep::Kind::nmf_init:
    case TraceStep::Kind::nmf_step:
      if (s.kind == TraceStep::Kind::nmf_init)
        std::printf("nmf start: relative error %.9g\n", s.rel_error);
      else
        std::printf("nmf iteration %d: relative error %.9g (decrease %.3g of itself)\n",
                    s.iteration, s.rel_error, s.change);
      std::printf("  W (surface):\n%s  H (view):\n%s", matrix_text(s.surface, "    ").c_str(),
                  matrix_text(s.view, "    ").c_str());
      break;
    case TraceStep::Kind::note: std::printf("note: %s\n", s.text.c_str()); break;
  }
}

struct FactorArgs {
  std::string file, method = "svd", solver = "fast", init = "nndsvd", nmf_algo = "hals";
  int rank = 1, max_iter = 0, channel = 0;
  double tol = 0;
  bool trace = false, json = false;
};

// Text mode prints matrices of at most this many entries (step-by-step study of small
// matrices); larger ones (a vertex's light-field matrix) are summarized, --json has them all.
constexpr Eigen::Index kMaxPrintedEntries = 400;
std::string shown(const Eigen::MatrixXd& m) {
  if (m.size() <= kMaxPrintedEntries) return matrix_text(m);
  return "  (" + std::to_string(m.rows()) + " x " + std::to_string(m.cols()) +
         " entries, not printed; --json prints them)\n";
}

int run_factor(const FactorArgs& args) {
  // A text matrix, or one channel of a light-field matrix file (.lfmat, lfm resample
  // --keep-intermediate).
  using lfm::cli::option_value;
  FactorOptions o;
  o.method = option_value("--method", [&] { return parse_method(args.method); });
  o.solver = option_value("--solver", [&] { return parse_solver(args.solver); });
  o.nmf_init = option_value("--init", [&] { return parse_nmf_init(args.init); });
  o.nmf_algo = option_value("--nmf-algo", [&] { return parse_nmf_algo(args.nmf_algo); });
  const Eigen::MatrixXd a = lfm::read_matrix_for_factor(args.file, args.channel);
  o.rank = args.rank;
  o.max_iter = args.max_iter;
  o.tol = args.tol;
  json trace = json::array();
  if (args.trace) {
    if (args.json)
      o.trace = [&](const TraceStep& s) { trace.push_back(trace_step_json(s)); };
    else
      o.trace = print_step;
  }
  if (!args.json)
    std::printf("matrix %s (%lld x %lld):\n%s", args.file.c_str(),
                static_cast<long long>(a.rows()), static_cast<long long>(a.cols()),
                shown(a).c_str());
  const Factorization f = factorize(a, o);
  const Eigen::MatrixXd rec = f.reconstruction();
  const FactorDiagnostics& d = f.diag;
  if (args.json) {
    json j = factorization_json(args.file, a, f);
    if (args.trace) j["trace"] = std::move(trace);
    std::cout << lfm::json_text(j, 2) << "\n";
    return lfm::cli::kExitOk;
  }
  std::printf("method %s (%s), K = %d: %d iteration(s), %s\n", d.method.c_str(),
              d.solver.c_str(), d.rank, d.iterations,
              d.converged ? "converged" : "NOT converged");
  if (!d.fallback.empty()) std::printf("fallback: %s\n", d.fallback.c_str());
  if (!d.note.empty()) std::printf("note: %s\n", d.note.c_str());
  std::printf("surface factors (%lld x %d, unit columns):\n%s",
              static_cast<long long>(f.surface.rows()), d.rank, shown(f.surface).c_str());
  std::printf("view factors (%lld x %d, carry the scale; sign rule: %s):\n%s",
              static_cast<long long>(f.view.rows()), d.rank, kSignRule,
              shown(f.view).c_str());
  std::printf("term energy (share of ||A||_F^2):");
  for (double e : f.term_energy) std::printf(" %s", lfm::format_value(e, 6).c_str());
  std::printf("\nreconstruction surface * view^T:\n%s", shown(rec).c_str());
  std::printf("residual A - reconstruction:\n%s", shown(a - rec).c_str());
  // Printed like every other value (an error within 1e-9 of 0 prints as 0); --json has bits.
  std::printf("relative Frobenius error ||A - S V^T|| / ||A||: %s\n",
              lfm::format_value(d.rel_error, 9).c_str());
  std::printf("Eckart-Young bound (best any rank-%d method can do): %s\n", d.rank,
              lfm::format_value(d.eckart_young_bound, 9).c_str());
  return lfm::cli::kExitOk;
}

const lfm::cli::Command factor_cmd{
    "", "factor",
    "factorize one small matrix (text file) step by step: svd, nmf or power iteration",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto a = std::make_shared<FactorArgs>();
      app.add_option("FILE", a->file,
                     "matrix text file (one row per line, whitespace separated, '#' comments) or "
                     "a .lfmat file from lfm resample --keep-intermediate")
          ->required();
      app.add_option("--channel", a->channel, "channel of a .lfmat file: 0 R, 1 G, 2 B")
          ->check(CLI::Range(0, 2))
          ->capture_default_str();
      app.add_option("--method", a->method, "svd | nmf | power")->capture_default_str();
      app.add_option("--rank,-k", a->rank, "number of terms K (>= 1)")
          ->capture_default_str()
          ->check(CLI::Range(1, 1 << 20));
      app.add_option("--solver", a->solver, "svd solver: dense (BDCSVD) | fast (subspace "
                                            "iteration)")->capture_default_str();
      app.add_option("--init", a->init, "nmf start: nndsvd | random")->capture_default_str();
      app.add_option("--nmf-algo", a->nmf_algo, "nmf updates: hals | mu")->capture_default_str();
      app.add_option("--max-iter", a->max_iter, "iteration limit (0: the method's default)")
          ->check(lfm::cli::integer_at_least(0));
      app.add_option("--tol", a->tol, "stopping tolerance (0: the method's default)")
          ->check(lfm::cli::number_at_least(0));
      app.add_flag("--trace", a->trace, "print every step");
      app.add_flag("--json", a->json, "print one JSON object");
      return [a] { return run_factor(*a); };
    }};

const lfm::cli::Command stability_cmd{
    "", "stability",
    "stability map: where each factorization method converges, degrades or fails",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto as_json = std::make_shared<bool>(false);
      auto reduced = std::make_shared<bool>(false);
      app.add_flag("--json", *as_json, "print one JSON object");
      app.add_flag("--reduced", *reduced, "the small sweep the test runs");
      return [as_json, reduced] {
        StabilityOptions so;
        so.reduced = *reduced;
        const std::vector<StabilityResult> rs = run_stability(so);
        if (*as_json) {
          std::cout << lfm::json_text(stability_json(rs), 2) << "\n";
          return lfm::cli::kExitOk;
        }
        std::printf("%-14s %-22s %2s %-11s %-10s %5s %-11s %-11s %s\n", "family", "case", "K",
                    "method", "status", "iters", "rel_error", "bound", "fallback / note");
        for (const StabilityResult& r : rs) {
          std::string extra = r.fallback;
          if (!r.note.empty()) extra += (extra.empty() ? "" : "; ") + r.note;
          if (!r.error.empty()) extra += (extra.empty() ? "" : "; ") + r.error;
          std::printf("%-14s %-22s %2d %-11s %-10s %5d %-11.4g %-11.4g %s%s\n", r.family.c_str(),
                      r.name.c_str(), r.rank, (r.method + "/" + r.solver).c_str(),
                      r.status.c_str(), r.iterations, r.rel_error, r.bound,
                      r.converged ? "" : "[not converged] ", extra.c_str());
        }
        return lfm::cli::kExitOk;
      };
    }};

const lfm::cli::Command bench_cmd{
    "bench", "factor",
    "time svd (dense, fast), nmf and power on 1000x1024 and 1000x256 matrices, K = 1..4",
    [](CLI::App& app) -> lfm::cli::Command::Action {
      auto as_json = std::make_shared<bool>(false);
      auto reps = std::make_shared<int>(3);
      auto chart = std::make_shared<std::string>();
      app.add_flag("--json", *as_json, "print one JSON object with `runs`");
      app.add_option("--repetitions", *reps, "repetitions per run (the median is reported)")
          ->capture_default_str()->check(lfm::cli::integer_at_least(1));
      app.add_option("--chart", *chart, "also draw relative error against time per size (SVG, gnuplot)");
      return [as_json, reps, chart] {
        FactorBenchOptions bo;
        bo.repetitions = *reps;
        if (lfm::stderr_is_terminal())
          bo.progress = [](const std::string& s) { std::fprintf(stderr, "%s\n", s.c_str()); };
        const std::vector<FactorBenchRun> runs = run_factor_bench(bo);
        if (*as_json) {
          std::cout << lfm::json_text(factor_bench_json(runs, *reps), 2) << std::endl;
        } else {
          std::printf("%-10s %2s %-11s %10s %8s %10s %12s %12s %6s %s\n", "size", "K", "method",
                      "seconds", "GFLOP/s", "dense/this", "rel_error", "bound", "iters",
                      "nmf: s to 1% (x fast svd)");
          for (const FactorBenchRun& r : runs) {
            std::string size = std::to_string(r.rows) + "x" + std::to_string(r.cols);
            std::printf("%-10s %2d %-11s %10.5f %8.2f %10.1f %12.6g %12.6g %6d", size.c_str(),
                        r.rank, (r.method + "/" + r.solver).c_str(), r.seconds, r.gflops,
                        r.ratio_to_dense, r.rel_error, r.bound, r.iterations);
            if (r.method == "nmf")
              std::printf(" %.5f (%.2fx)", r.seconds_to_1pct, r.ratio_1pct_to_fast_svd);
            std::printf("\n");
          }
        }
        std::fflush(stdout);
        // Drawn after the results are printed, so a chart that cannot be drawn loses nothing.
        if (!chart->empty()) lfm::write_chart_svg(factor_bench_chart(runs), *chart);
        return lfm::cli::kExitOk;
      };
    }};

}  // namespace
