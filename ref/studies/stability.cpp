// The stability sweep and the shared matrix generators (see stability.h).
#include "ref/studies/stability.h"

#include "ref/factorization/factor_detail.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <exception>

namespace lfm::factor {

Eigen::MatrixXd matrix_with_spectrum(Eigen::Index rows, Eigen::Index cols,
                                     const Eigen::VectorXd& sigma, std::uint64_t seed) {
  detail::Rng rng(seed);
  const Eigen::Index s = sigma.size();
  const Eigen::MatrixXd u = detail::orthonormal_basis(rng.normal_matrix(rows, s));
  const Eigen::MatrixXd v = detail::orthonormal_basis(rng.normal_matrix(cols, s));
  return u * sigma.asDiagonal() * v.transpose();
}

Eigen::MatrixXd nonneg_low_rank(Eigen::Index rows, Eigen::Index cols, int rank, double noise,
                                std::uint64_t seed) {
  detail::Rng rng(seed);
  Eigen::MatrixXd w(rows, rank), h(cols, rank);
  for (Eigen::Index j = 0; j < rank; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) w(i, j) = rng.uniform();
  for (Eigen::Index j = 0; j < rank; ++j)
    for (Eigen::Index i = 0; i < cols; ++i) h(i, j) = rng.uniform();
  Eigen::MatrixXd a = w * h.transpose();
  const double amp = noise * a.mean();
  if (amp > 0)
    for (Eigen::Index j = 0; j < cols; ++j)
      for (Eigen::Index i = 0; i < rows; ++i) a(i, j) += amp * rng.uniform();
  return a;
}

namespace {

std::string sci(const char* key, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s=%.0e", key, v);
  return buf;
}

// sigma_i = kappa^(-i/(r-1)), i = 0..r-1: condition number kappa, geometric spectrum.
Eigen::VectorXd graded(Eigen::Index r, double kappa) {
  Eigen::VectorXd s(r);
  for (Eigen::Index i = 0; i < r; ++i)
    s(i) = std::pow(kappa, -static_cast<double>(i) / static_cast<double>(r - 1));
  return s;
}

}  // namespace

std::vector<StabilityCase> stability_cases(bool reduced) {
  const Eigen::Index m = reduced ? 48 : 200, n = reduced ? 32 : 128;
  const Eigen::Index r = std::min(m, n);
  std::vector<StabilityCase> cases;
  auto add = [&](std::string family, std::string name, double p, Eigen::MatrixXd a) {
    cases.push_back({std::move(family), std::move(name), p, std::move(a)});
  };
  std::uint64_t seed = 0x5eed0001;
  // Noise over a non-negative rank-4 signal: where NMF should reach the SVD bound.
  const std::vector<double> noises =
      reduced ? std::vector<double>{0, 1e-2, 1} : std::vector<double>{0, 1e-8, 1e-4, 1e-2, 1e-1, 1};
  for (double nz : noises) add("noise", sci("noise", nz), nz, nonneg_low_rank(m, n, 4, nz, ++seed));
  // Condition number of a signed geometric spectrum.
  const std::vector<double> kappas =
      reduced ? std::vector<double>{1e2, 1e16}
              : std::vector<double>{1e1, 1e4, 1e8, 1e12, 1e16, 1e100};
  for (double k : kappas)
    add("condition", sci("kappa", k), k, matrix_with_spectrum(m, n, graded(r, k), ++seed));
  // Repeated singular values: sigma_1..5 = 1, 1-g, 1-2g, 1-3g, 1-4g, then a clear gap.
  const std::vector<double> gaps =
      reduced ? std::vector<double>{0, 1e-2} : std::vector<double>{0, 1e-12, 1e-6, 1e-3, 1e-1};
  for (double g : gaps) {
    Eigen::VectorXd s(r);
    for (Eigen::Index i = 0; i < r; ++i)
      s(i) = i < 5 ? 1 - static_cast<double>(i) * g : 0.3 * std::pow(0.9, static_cast<double>(i));
    add("repeated", sci("gap", g), g, matrix_with_spectrum(m, n, s, ++seed));
  }
  // Dynamic range: rows of a non-negative rank-4 matrix scaled from 1 down to 10^-range, and
  // whole matrices scaled to 1e-300 and 1e+300.
  const std::vector<double> ranges =
      reduced ? std::vector<double>{300} : std::vector<double>{20, 150, 300};
  for (double range : ranges) {
    Eigen::MatrixXd a = nonneg_low_rank(m, n, 4, 1e-3, ++seed);
    for (Eigen::Index i = 0; i < m; ++i)
      a.row(i) *= std::pow(10.0, -range * static_cast<double>(i) / static_cast<double>(m - 1));
    char name[48];
    std::snprintf(name, sizeof name, "rows_1..1e-%.0f", range);
    add("dynamic_range", name, range, a);
  }
  add("dynamic_range", "scaled=1e-300", 1e-300, nonneg_low_rank(m, n, 4, 1e-3, ++seed) * 1e-300);
  if (!reduced)
    add("dynamic_range", "scaled=1e+300", 1e300, nonneg_low_rank(m, n, 4, 1e-3, ++seed) * 1e300);
  // Zero blocks and degenerate shapes.
  {
    Eigen::MatrixXd a = nonneg_low_rank(m, n, 4, 1e-2, ++seed);
    a.row(m / 2).setZero();
    a.col(n / 3).setZero();
    add("zero_blocks", "zero_row_and_column", 0, a);
    Eigen::MatrixXd b = nonneg_low_rank(m, n, 4, 1e-2, ++seed);
    b.topLeftCorner(m / 2, n / 2).setZero();
    add("zero_blocks", "zero_quarter", 0, b);
    add("zero_blocks", "zero_matrix", 0, Eigen::MatrixXd::Zero(m, n));
    add("zero_blocks", "rank_2_(K>rank)", 2, nonneg_low_rank(m, n, 2, 0, ++seed));
    add("zero_blocks", "3x3_(K>min)", 3, nonneg_low_rank(3, 3, 3, 0, ++seed));
    add("zero_blocks", "one_column", 1, nonneg_low_rank(m, 1, 1, 0, ++seed));
  }
  return cases;
}

std::vector<FactorOptions> stability_methods() {
  std::vector<FactorOptions> ms;
  FactorOptions o;
  o.compute_bound = false;
  o.method = Method::svd;
  o.solver = SvdSolver::dense;
  ms.push_back(o);
  o.solver = SvdSolver::fast;
  ms.push_back(o);
  o.method = Method::nmf;
  o.nmf_algo = NmfAlgo::hals;
  ms.push_back(o);
  o.nmf_algo = NmfAlgo::mu;
  ms.push_back(o);
  o.method = Method::power;
  ms.push_back(o);
  return ms;
}

std::vector<StabilityResult> run_stability(const StabilityOptions& opts) {
  std::vector<StabilityResult> results;
  for (const StabilityCase& c : stability_cases(opts.reduced)) {
    for (int k : opts.ranks) {
      const double bound = eckart_young_bound(c.matrix, k);
      for (FactorOptions fo : stability_methods()) {
        fo.rank = k;
        StabilityResult r;
        r.family = c.family;
        r.name = c.name;
        r.parameter = c.parameter;
        r.rank = k;
        r.method = std::string(to_string(fo.method));
        r.solver = fo.method == Method::svd   ? std::string(to_string(fo.solver))
                   : fo.method == Method::nmf ? std::string(to_string(fo.nmf_algo))
                                              : "power";
        r.bound = bound;
        try {
          const Factorization f = factorize(c.matrix, fo);
          r.converged = f.diag.converged;
          r.rel_error = f.diag.rel_error;
          r.iterations = f.diag.iterations;
          r.fallback = f.diag.fallback;
          r.note = f.diag.note;
          const bool finite = f.surface.allFinite() && f.view.allFinite() &&
                              std::isfinite(f.diag.rel_error);
          if (!finite)
            r.status = "fails";
          else if (r.rel_error > kDegradeFactor * bound + kErrorFloor)
            r.status = "degrades";
          else if (!r.converged)
            r.status = "not_converged";
          else
            r.status = "converges";
        } catch (const std::exception& e) {
          r.status = "fails";
          r.error = e.what();
        }
        results.push_back(std::move(r));
      }
    }
  }
  return results;
}

nlohmann::json stability_json(const std::vector<StabilityResult>& results) {
  using nlohmann::json;
  json cases = json::array();
  for (const StabilityResult& r : results)
    cases.push_back({{"family", r.family}, {"case", r.name}, {"parameter", r.parameter},
                     {"method", r.method}, {"solver", r.solver}, {"rank", r.rank},
                     {"status", r.status}, {"converged", r.converged}, {"rel_error", r.rel_error},
                     {"bound", r.bound}, {"iterations", r.iterations}, {"fallback", r.fallback},
                     {"note", r.note}, {"error", r.error}});
  return {{"degrade_factor", kDegradeFactor}, {"error_floor", kErrorFloor}, {"results", std::move(cases)}};
}

}  // namespace lfm::factor
