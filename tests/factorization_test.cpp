// Factorization stage: every method against the Eckart-Young bound, NMF's guarantees, power
// iteration against SVD, bad input, determinism across runs and threads, the sign rule, the
// hand-made matrices in cases/matrices, and the text matrix format.
#include "ref/base/matrix_io.h"
#include "ref/factorization/factor_detail.h"
#include "ref/factorization/factorization.h"
#include "ref/studies/stability.h"

#include <doctest/doctest.h>

#include <Eigen/SVD>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

using namespace lfm::factor;

namespace {

// The demand: svd's error equals the bound to 1e-9 relative.
constexpr double kSvdBoundTol = 1e-9;
// Power vs svd where singular values are separated (the issue).
constexpr double kPowerVsSvdTol = 1e-6;

Eigen::MatrixXd uniform_matrix(Eigen::Index m, Eigen::Index n, std::uint64_t seed) {
  detail::Rng rng(seed);
  Eigen::MatrixXd a(m, n);
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = 0; i < m; ++i) a(i, j) = rng.uniform() - 0.5;
  return a;
}

Eigen::VectorXd graded_spectrum(Eigen::Index r) {  // sigma_i = 10^(-2i)
  Eigen::VectorXd s(r);
  for (Eigen::Index i = 0; i < r; ++i) s(i) = std::pow(10.0, -2.0 * static_cast<double>(i));
  return s;
}

FactorOptions opts_for(Method m, int k) {
  FactorOptions o;
  o.method = m;
  o.rank = k;
  return o;
}

bool same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<size_t>(a.size())) == 0;
}

void check_finite(const Factorization& f) {
  CHECK(f.surface.allFinite());
  CHECK(f.view.allFinite());
  CHECK(std::isfinite(f.diag.rel_error));
  CHECK(std::isfinite(f.diag.eckart_young_bound));
  for (double e : f.term_energy) CHECK(std::isfinite(e));
}

std::filesystem::path case_path(const char* name) {
  return std::filesystem::path(LFM_SOURCE_DIR) / "cases" / "matrices" / name;
}

}  // namespace

TEST_CASE("svd error equals the Eckart-Young bound on random and graded spectra, both solvers") {
  const Eigen::MatrixXd random = uniform_matrix(150, 90, 11);
  const Eigen::MatrixXd graded = matrix_with_spectrum(120, 80, graded_spectrum(40), 12);
  for (const Eigen::MatrixXd* a : {&random, &graded})
    for (SvdSolver solver : {SvdSolver::dense, SvdSolver::fast})
      for (int k = 1; k <= 4; ++k) {
        FactorOptions o = opts_for(Method::svd, k);
        o.solver = solver;
        const Factorization f = factorize(*a, o);
        CAPTURE(k);
        CAPTURE(std::string(to_string(solver)));
        CAPTURE(a == &random ? "random" : "graded");
        CHECK(f.diag.converged);
        CHECK(f.diag.fallback.empty());
        CHECK(std::abs(f.diag.rel_error - f.diag.eckart_young_bound) <=
              kSvdBoundTol * f.diag.eckart_young_bound);
        // The bound is independent of the method: check it against a direct Jacobi SVD.
        Eigen::JacobiSVD<Eigen::MatrixXd> jac(*a);
        const Eigen::VectorXd& s = jac.singularValues();
        const double tail = s.tail(s.size() - k).squaredNorm();
        CHECK(std::abs(f.diag.eckart_young_bound - std::sqrt(tail / s.squaredNorm())) <=
              1e-9 * f.diag.eckart_young_bound);
      }
}

TEST_CASE("fast svd falls back to dense when min(rows, cols) <= K + 1, and says so") {
  const Eigen::MatrixXd a = uniform_matrix(40, 4, 3);
  FactorOptions o = opts_for(Method::svd, 3);
  o.solver = SvdSolver::fast;
  const Factorization f = factorize(a, o);
  CHECK(f.diag.fallback.find("dense") != std::string::npos);
  CHECK(std::abs(f.diag.rel_error - f.diag.eckart_young_bound) <=
        kSvdBoundTol * f.diag.eckart_young_bound);
  // One power step cannot settle a flat spectrum to the test's tolerance: dense fallback.
  const Eigen::MatrixXd flat = uniform_matrix(200, 120, 4);
  o.rank = 2;
  o.max_iter = 2;
  const Factorization g = factorize(flat, o);
  CHECK(g.diag.fallback.find("did not settle") != std::string::npos);
  CHECK(std::abs(g.diag.rel_error - g.diag.eckart_young_bound) <=
        kSvdBoundTol * g.diag.eckart_young_bound);
}

TEST_CASE("nmf (HALS, NNDSVD start) is within 1% of the bound on non-negative low rank + noise") {
  for (double noise : {0.01, 0.1}) {
    const Eigen::MatrixXd a = nonneg_low_rank(150, 100, 4, noise, 21);
    for (int k = 1; k <= 4; ++k) {
      const Factorization f = factorize(a, opts_for(Method::nmf, k));
      CAPTURE(k);
      CAPTURE(noise);
      CHECK(f.diag.rel_error <= 1.01 * f.diag.eckart_young_bound);
      CHECK(f.diag.rel_error >= f.diag.eckart_young_bound * (1 - 1e-12));  // cannot beat it
      CHECK(f.surface.minCoeff() >= 0);
      CHECK(f.view.minCoeff() >= 0);
    }
  }
}

TEST_CASE("nmf with K = 1 equals the svd result on a non-negative matrix") {
  const Eigen::MatrixXd a = nonneg_low_rank(120, 70, 3, 0.2, 31);
  for (NmfAlgo algo : {NmfAlgo::hals, NmfAlgo::mu}) {
    FactorOptions o = opts_for(Method::nmf, 1);
    o.nmf_algo = algo;
    const Factorization n = factorize(a, o);
    const Factorization s = factorize(a, opts_for(Method::svd, 1));
    CHECK((n.reconstruction() - s.reconstruction()).norm() <= 1e-9 * a.norm());
    CHECK(std::abs(n.diag.rel_error - s.diag.rel_error) <= 1e-9 * s.diag.rel_error);
  }
  // From a random start HALS gets there too (more slowly): the K = 1 optimum is unique.
  FactorOptions o = opts_for(Method::nmf, 1);
  o.nmf_init = NmfInit::random;
  o.tol = 1e-12;
  const Factorization n = factorize(a, o);
  CHECK(n.diag.rel_error <= n.diag.eckart_young_bound * (1 + 1e-9));
}

TEST_CASE("no NaN: zero rows and columns, zero matrix, K > rank, K > min(rows, cols)") {
  Eigen::MatrixXd zrc = nonneg_low_rank(30, 20, 3, 0.1, 41);
  zrc.row(7).setZero();
  zrc.col(4).setZero();
  const Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(10, 6);
  const Eigen::MatrixXd rank2 = nonneg_low_rank(25, 15, 2, 0, 42);
  const Eigen::MatrixXd tiny = nonneg_low_rank(3, 2, 2, 0.3, 43);
  std::vector<FactorOptions> methods = stability_methods();
  FactorOptions random_nmf = opts_for(Method::nmf, 1);
  random_nmf.nmf_init = NmfInit::random;
  methods.push_back(random_nmf);
  for (FactorOptions o : methods)
    for (const Eigen::MatrixXd* a : std::vector<const Eigen::MatrixXd*>{&zrc, &zero, &rank2, &tiny})
      for (int k : {1, 3, 4}) {
        o.rank = k;
        o.compute_bound = true;
        const Factorization f = factorize(*a, o);
        CAPTURE(k);
        CAPTURE(f.diag.method + "/" + f.diag.solver);
        check_finite(f);
        CHECK(f.surface.cols() == k);
        CHECK(f.view.cols() == k);
        if (a == &zero) {
          CHECK(f.diag.rel_error == 0);
          CHECK(f.surface.isZero(0));
          CHECK(f.view.isZero(0));
        }
        if (a == &zrc) {  // the zero row and column stay exactly zero, except where MU's
          // epsilon-guarded division cannot restore an entry (it never goes negative either)
          const Eigen::MatrixXd r = f.reconstruction();
          CHECK(r.row(7).cwiseAbs().maxCoeff() <= 1e-12);
          CHECK(r.col(4).cwiseAbs().maxCoeff() <= 1e-12);
        }
        if (o.method == Method::svd || (o.method == Method::nmf && a != &zrc && k <= 2))
          CHECK(f.diag.rel_error <= 1.01 * f.diag.eckart_young_bound + kErrorFloor);
      }
}

TEST_CASE("nmf reaches an exact factorization at K = 4 where non-negative rank 4 > rank 3") {
  const Eigen::MatrixXd a = lfm::read_matrix_text(case_path("nonneg_rank.txt"));
  const Factorization s3 = factorize(a, opts_for(Method::svd, 3));
  CHECK(s3.diag.rel_error <= 1e-12);
  const Factorization n3 = factorize(a, opts_for(Method::nmf, 3));
  CHECK(n3.diag.rel_error > 0.05);  // non-negative rank 4: three terms cannot be exact
  const Factorization n4 = factorize(a, opts_for(Method::nmf, 4));
  CHECK(n4.diag.rel_error <= 1e-9);
}

TEST_CASE("power matches svd where singular values are separated") {
  Eigen::VectorXd s(30);
  for (Eigen::Index i = 0; i < s.size(); ++i) s(i) = std::pow(0.7, static_cast<double>(i));
  const Eigen::MatrixXd a = matrix_with_spectrum(100, 60, s, 51);
  for (int k = 1; k <= 4; ++k) {
    const Factorization p = factorize(a, opts_for(Method::power, k));
    const Factorization d = factorize(a, [&] {
      FactorOptions o = opts_for(Method::svd, k);
      o.solver = SvdSolver::dense;
      return o;
    }());
    CAPTURE(k);
    CHECK(p.diag.converged);
    CHECK((p.reconstruction() - d.reconstruction()).norm() <= kPowerVsSvdTol * a.norm());
    // Subspaces: the projector onto the surface factors agrees.
    const Eigen::MatrixXd pp = p.surface * p.surface.transpose();
    const Eigen::MatrixXd pd = d.surface * d.surface.transpose();
    CHECK((pp - pd).norm() <= kPowerVsSvdTol);
    for (int t = 0; t < k; ++t)
      CHECK(std::abs(p.term_energy[t] - d.term_energy[t]) <= kPowerVsSvdTol);
  }
}

TEST_CASE("power: slow terms start from the Gram matrix and still end at svd's factors") {
  // sigma_{i+1} / sigma_i = 0.95: about 220 iterations per term on R alone at tol 1e-10; the
  // Gram start (factor_power.cpp) leaves R a few iterations per term after the first.
  Eigen::VectorXd s(40);
  for (Eigen::Index i = 0; i < s.size(); ++i) s(i) = std::pow(0.95, static_cast<double>(i));
  const Eigen::MatrixXd a = matrix_with_spectrum(200, 80, s, 71);
  const Factorization p = factorize(a, opts_for(Method::power, 3));
  FactorOptions dense = opts_for(Method::svd, 3);
  dense.solver = SvdSolver::dense;
  const Factorization d = factorize(a, dense);
  CHECK(p.diag.converged);
  CHECK(p.diag.iterations < 100);
  CHECK((p.reconstruction() - d.reconstruction()).norm() <= kPowerVsSvdTol * a.norm());
  CHECK(p.diag.rel_error <= d.diag.rel_error * (1 + kPowerVsSvdTol));
}

TEST_CASE("power reports non-convergence where singular values are not separated") {
  Eigen::VectorXd s(20);
  for (Eigen::Index i = 0; i < s.size(); ++i)
    s(i) = i == 0 ? 1.0 : i == 1 ? 1.0 - 1e-7 : 0.5 * std::pow(0.8, static_cast<double>(i));
  const Eigen::MatrixXd a = matrix_with_spectrum(60, 40, s, 61);
  const Factorization p = factorize(a, opts_for(Method::power, 1));
  CHECK_FALSE(p.diag.converged);
  CHECK(p.diag.note.find("did not converge") != std::string::npos);
  CHECK(p.diag.iterations == kDefaultMaxIterPower);
  check_finite(p);
  // The case file says the same through the text format.
  const Factorization q =
      factorize(lfm::read_matrix_text(case_path("near_repeated.txt")), opts_for(Method::power, 1));
  CHECK_FALSE(q.diag.converged);
}

TEST_CASE("bad input is refused with a clear message") {
  using lfm::parse_matrix_text;
  auto message = [](auto&& fn) -> std::string {
    try {
      fn();
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  };
  std::string m = message([] { parse_matrix_text("1 2\n3 nan\n", "x.txt"); });
  CHECK(m.find("x.txt:2") != std::string::npos);
  CHECK(m.find("finite") != std::string::npos);
  m = message([] { parse_matrix_text("# c\n1 inf\n", "x.txt"); });
  CHECK(m.find("x.txt:2") != std::string::npos);
  m = message([] { parse_matrix_text("# only a comment\n\n", "e.txt"); });
  CHECK(m.find("e.txt") != std::string::npos);
  CHECK(m.find("no matrix rows") != std::string::npos);
  m = message([] { parse_matrix_text("1 2 3\n# gap\n4 5\n", "r.txt"); });
  CHECK(m.find("r.txt:3") != std::string::npos);
  CHECK(m.find("row 2 has 2 entries but row 1 (line 1) has 3") != std::string::npos);
  m = message([] { parse_matrix_text("1 2,3\n", "c.txt"); });
  CHECK(m.find("c.txt:1: entry 2 '2,3' is not a number") != std::string::npos);
  m = message([] { parse_matrix_text("1e999\n", "o.txt"); });
  CHECK(m.find("out of the range") != std::string::npos);
  m = message([] { factorize(Eigen::MatrixXd(Eigen::MatrixXd::Ones(3, 3)), opts_for(Method::svd, 0)); });
  CHECK(m.find("K = 0") != std::string::npos);
  m = message([] { factorize(Eigen::MatrixXd(0, 3), opts_for(Method::svd, 1)); });
  CHECK(m.find("empty matrix") != std::string::npos);
  Eigen::MatrixXd a = Eigen::MatrixXd::Ones(3, 3);
  a(1, 2) = std::nan("");
  m = message([&] { factorize(a, opts_for(Method::nmf, 1)); });
  CHECK(m.find("row 2, column 3") != std::string::npos);
  m = message([] { parse_method("factor4"); });
  CHECK(m.find("not implemented") != std::string::npos);
  m = message([] { lfm::read_matrix_text("/nonexistent/m.txt"); });
  CHECK(m.find("cannot open") != std::string::npos);
  // Comments, tabs, '+' and exponents are accepted.
  const Eigen::MatrixXd ok = parse_matrix_text("# h\n1\t+2 # tail\n\n3e0 -4.5\n", "ok.txt");
  CHECK(ok.rows() == 2);
  CHECK(ok(0, 1) == 2);
  CHECK(ok(1, 1) == -4.5);
}

TEST_CASE("determinism: bit-identical factors across runs and inside a pool of 2 threads") {
  const Eigen::MatrixXd a = nonneg_low_rank(90, 70, 3, 0.1, 71);
  std::vector<FactorOptions> methods = stability_methods();
  for (FactorOptions& o : methods) o.rank = 3;
  std::vector<Factorization> first;
  for (const FactorOptions& o : methods) first.push_back(factorize(a, o));
  std::vector<Factorization> again;
  for (const FactorOptions& o : methods) again.push_back(factorize(a, o));
  // Two workers, each factorizing every method, concurrently.
  std::vector<Factorization> pooled[2];
  std::vector<std::thread> pool;
  for (int w = 0; w < 2; ++w)
    pool.emplace_back([&, w] {
      for (const FactorOptions& o : methods) pooled[w].push_back(factorize(a, o));
    });
  for (std::thread& t : pool) t.join();
  for (size_t i = 0; i < methods.size(); ++i) {
    CAPTURE(first[i].diag.method + "/" + first[i].diag.solver);
    for (const Factorization* g : {&again[i], &pooled[0][i], &pooled[1][i]}) {
      CHECK(same_bits(first[i].surface, g->surface));
      CHECK(same_bits(first[i].view, g->view));
      CHECK(first[i].diag.rel_error == g->diag.rel_error);
    }
  }
}

TEST_CASE("sign rule, normalization and energy order") {
  const Eigen::MatrixXd a = uniform_matrix(50, 30, 81);
  for (Method m : {Method::svd, Method::power}) {
    const Factorization f = factorize(a, opts_for(m, 4));
    for (int t = 0; t < 4; ++t) {
      CHECK(std::abs(f.surface.col(t).norm() - 1) <= 1e-12);
      Eigen::Index i = 0;
      f.view.col(t).cwiseAbs().maxCoeff(&i);  // first index of the maximum
      CHECK(f.view(i, t) > 0);
      if (t > 0) CHECK(f.term_energy[t] <= f.term_energy[t - 1]);
      CHECK(std::abs(f.term_energy[t] - f.view.col(t).squaredNorm() / a.squaredNorm()) <=
            1e-12);
    }
  }
  // Flipping the input's sign flips the surface factors only: the rule is on the view side.
  const Factorization p = factorize(a, opts_for(Method::svd, 2));
  const Factorization q = factorize(Eigen::MatrixXd(-a), opts_for(Method::svd, 2));
  CHECK((p.surface + q.surface).norm() <= 1e-10);
  CHECK((p.view - q.view).norm() <= 1e-10);
  // NMF terms are non-negative and ordered by energy too.
  const Factorization n = factorize(nonneg_low_rank(40, 30, 3, 0.1, 82), opts_for(Method::nmf, 3));
  CHECK(n.term_energy[0] >= n.term_energy[1]);
  CHECK(n.term_energy[1] >= n.term_energy[2]);
}

TEST_CASE("extreme scales: 1e-300 and 1e+300 matrices factorize like the unit-scale one") {
  const Eigen::MatrixXd a = nonneg_low_rank(40, 30, 2, 0.1, 91);
  for (Method m : {Method::svd, Method::nmf, Method::power}) {
    const Factorization f = factorize(a, opts_for(m, 2));
    for (double s : {0x1p-990, 0x1p+990}) {  // exact powers of two near 1e-300 and 1e+300
      const Factorization g = factorize(Eigen::MatrixXd(a * s), opts_for(m, 2));
      check_finite(g);
      CHECK(same_bits(f.surface, g.surface));
      CHECK(same_bits(Eigen::MatrixXd(f.view * s), g.view));
      CHECK(f.diag.rel_error == g.diag.rel_error);
    }
    const Factorization h = factorize(Eigen::MatrixXd(a * 1e-300), opts_for(m, 2));
    CHECK(std::abs(h.diag.rel_error - f.diag.rel_error) <= 1e-9);
  }
}

TEST_CASE("the hand-made matrices behave as their headers say") {
  const Eigen::MatrixXd good = lfm::read_matrix_text(case_path("good.txt"));
  for (Method m : {Method::svd, Method::nmf, Method::power}) {
    const Factorization f = factorize(good, opts_for(m, 1));
    CHECK(f.diag.rel_error <= 1e-12);
    const Eigen::MatrixXd r = f.reconstruction();
    for (Eigen::Index i = 0; i < r.size(); ++i)
      CHECK(lfm::format_value(r(i)) == lfm::format_value(good(i)));
  }
  const Eigen::MatrixXd bad = lfm::read_matrix_text(case_path("bad.txt"));
  CHECK(factorize(bad, opts_for(Method::svd, 1)).diag.rel_error > 0.1);
  CHECK(factorize(bad, opts_for(Method::svd, 2)).diag.rel_error > 0.1);
  CHECK(factorize(bad, opts_for(Method::svd, 3)).diag.rel_error <= 1e-12);
  const Eigen::MatrixXd zrc = lfm::read_matrix_text(case_path("zero_row_col.txt"));
  FactorOptions mu = opts_for(Method::nmf, 2);
  mu.nmf_algo = NmfAlgo::mu;
  for (const FactorOptions& o : {opts_for(Method::svd, 2), opts_for(Method::nmf, 2), mu,
                                 opts_for(Method::power, 2)}) {
    const Factorization f = factorize(zrc, o);
    check_finite(f);
    CHECK(f.reconstruction().row(1).isZero(0));
    CHECK(f.reconstruction().col(2).isZero(0));
  }
}

TEST_CASE("float input and trace") {
  const Eigen::MatrixXd a = nonneg_low_rank(30, 20, 2, 0.1, 101);
  const Eigen::MatrixXf af = a.cast<float>();
  const Factorization f = factorize(af, opts_for(Method::svd, 2));
  const Factorization g = factorize(Eigen::MatrixXd(af.cast<double>()), opts_for(Method::svd, 2));
  CHECK(same_bits(f.surface, g.surface));
  // Trace: power reports each iteration; its last Rayleigh quotient is the singular value.
  FactorOptions o = opts_for(Method::power, 1);
  std::vector<TraceStep> steps;
  o.trace = [&](const TraceStep& s) { steps.push_back(s); };
  const Factorization p = factorize(a, o);
  REQUIRE(steps.size() >= 2);
  CHECK(steps.back().kind == TraceStep::Kind::power_term);
  CHECK(static_cast<int>(steps.size()) == p.diag.iterations + 1);
  CHECK(std::abs(steps.back().rayleigh - std::sqrt(p.term_energy[0]) * a.norm()) <=
        1e-9 * a.norm());
  // NMF's trace errors decrease (HALS is monotone) and end at the final error.
  o = opts_for(Method::nmf, 2);
  steps.clear();
  o.trace = [&](const TraceStep& s) { steps.push_back(s); };
  const Factorization n = factorize(a, o);
  REQUIRE(steps.size() >= 2);
  for (size_t i = 1; i < steps.size(); ++i)
    CHECK(steps[i].rel_error <= steps[i - 1].rel_error * (1 + 1e-12));
  CHECK(std::abs(steps.back().rel_error - n.diag.rel_error) <= 1e-9);
}

TEST_CASE("text matrix format: round trip and integer printing") {
  const Eigen::MatrixXd a = uniform_matrix(4, 3, 111);
  const auto path = std::filesystem::temp_directory_path() / "lfm_factor_roundtrip.txt";
  lfm::write_matrix_text(path, a, "round trip\nsecond line");
  const Eigen::MatrixXd b = lfm::read_matrix_text(path);
  CHECK(same_bits(a, b));
  std::filesystem::remove(path);
  CHECK(lfm::format_value(3.0000000000001) == "3");
  CHECK(lfm::format_value(-1e-13) == "0");
  CHECK(lfm::format_value(2.5) == "2.5");
  CHECK(lfm::format_value(1.0 / 3.0) == "0.333333");
}
