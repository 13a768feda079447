// One summation order for Eigen's products whatever the machine's caches
// (ref/base/eigen_blocking.h): Eigen's blocking follows the cache sizes it is given, so the
// same product sums differently under another L1; the factorization pins the sizes at its
// entry points and gives the same bits whatever sizes Eigen had before the call.
#include "ref/base/eigen_blocking.h"
#include "ref/factorization/adaptive_rank.h"
#include "ref/factorization/factorization.h"

#include <doctest/doctest.h>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

using namespace lfm;

namespace {

// The L1 data caches of common x86-64 cores: 32 KiB (Skylake, Zen 2 to 4), 48 KiB (Ice Lake
// and later Intel cores, Zen 5), and a small one.
constexpr std::ptrdiff_t kOtherL1[] = {32 * 1024, 16 * 1024, 64 * 1024};

// Depth of the products below: longer than Eigen's inner block under any of the L1 sizes above.
constexpr Eigen::Index kRows = 2400;

Eigen::MatrixXd random_matrix(Eigen::Index rows, Eigen::Index cols, std::uint64_t seed) {
  std::mt19937_64 g(seed);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = static_cast<double>(g() >> 11) * 0x1.0p-53;
  return m;
}

bool same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

Eigen::Index differing(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  Eigen::Index n = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i)
    n += std::memcmp(a.data() + i, b.data() + i, sizeof(double)) != 0;
  return n;
}

// Eigen's cache sizes set to another machine's, its L2 and L3 kept.
void other_machine(std::ptrdiff_t l1) { Eigen::setCpuCacheSizes(l1, kEigenL2Bytes, kEigenL3Bytes); }

}  // namespace

TEST_CASE("Eigen's inner block and its sums follow the L1 size it is given") {
  const Eigen::MatrixXd s = random_matrix(kRows, 64, 1), y = random_matrix(kRows, 9, 2);
  pin_eigen_blocking();
  Eigen::Index k = kRows, m = 64, n = 9;
  Eigen::internal::computeProductBlockingSizes<double, double, 1>(k, m, n);
  const Eigen::Index pinned_kc = k;
  CHECK(pinned_kc < kRows);
  const Eigen::MatrixXd pinned = s.transpose() * y;  // the fast svd's S^T Y
  for (std::ptrdiff_t l1 : kOtherL1) {
    CAPTURE(l1);
    other_machine(l1);
    Eigen::Index k2 = kRows, m2 = 64, n2 = 9;
    Eigen::internal::computeProductBlockingSizes<double, double, 1>(k2, m2, n2);
    CHECK(k2 != pinned_kc);
    const Eigen::MatrixXd other = s.transpose() * y;
    // Another block length sums the 2,400 terms in another order: some results differ in
    // their last bits (here hundreds of the 576).
    CHECK(differing(pinned, other) > 0);
    CHECK((pinned - other).cwiseAbs().maxCoeff() < 1e-12 * pinned.cwiseAbs().maxCoeff());
  }
  pin_eigen_blocking();
  CHECK(Eigen::l1CacheSize() == kEigenL1Bytes);
  CHECK(Eigen::l2CacheSize() == kEigenL2Bytes);
  CHECK(Eigen::l3CacheSize() == kEigenL3Bytes);
  CHECK(same_bits(s.transpose() * y, pinned));
}

TEST_CASE("the factorization gives the same bits whatever cache sizes Eigen had before it") {
  // Rank 3 plus noise, rows as a vertex ring's texels (more than any inner block).
  const Eigen::MatrixXd a =
      random_matrix(kRows, 3, 3) * random_matrix(3, 40, 4) + 0.01 * random_matrix(kRows, 40, 5);
  // A product input: 12 views, each of the 40 cells blending three of them.
  const Eigen::MatrixXd samples = random_matrix(kRows, 12, 6);
  std::vector<Eigen::Triplet<double>> entries;
  for (int c = 0; c < 40; ++c)
    for (int q = 0; q < 3; ++q) entries.emplace_back((c + 5 * q) % 12, c, 0.25 + 0.25 * q);
  Eigen::SparseMatrix<double> blend(12, 40);
  blend.setFromTriplets(entries.begin(), entries.end());

  struct Run {
    std::string name;
    factor::FactorOptions opts;
    bool product;
  };
  std::vector<Run> runs;
  for (factor::Method method : {factor::Method::svd, factor::Method::nmf, factor::Method::power}) {
    Run r{std::string(factor::to_string(method)), {}, false};
    r.opts.method = method;
    r.opts.rank = 3;
    r.opts.max_iter = method == factor::Method::nmf ? 30 : 0;
    runs.push_back(r);
  }
  runs.push_back(runs[0]);
  runs.back().name = "svd on samples x blend";
  runs.back().product = true;

  for (const Run& run : runs) {
    CAPTURE(run.name);
    auto factorize = [&] {
      return run.product ? factor::factorize(samples, blend, run.opts) : factor::factorize(a, run.opts);
    };
    pin_eigen_blocking();
    const factor::Factorization pinned = factorize();
    const Eigen::MatrixXf formed = (run.product ? Eigen::MatrixXd(samples * blend) : a).cast<float>();
    const Eigen::MatrixXf surface = pinned.surface.cast<float>(), view = pinned.view.cast<float>();
    const std::vector<double> pinned_errors = truncation_errors(formed, surface, view);
    for (std::ptrdiff_t l1 : kOtherL1) {
      CAPTURE(l1);
      other_machine(l1);
      const factor::Factorization f = factorize();
      CHECK(same_bits(f.surface, pinned.surface));
      CHECK(same_bits(f.view, pinned.view));
      CHECK(f.diag.rel_error == pinned.diag.rel_error);
      CHECK(f.diag.eckart_young_bound == pinned.diag.eckart_young_bound);
      CHECK(Eigen::l1CacheSize() == kEigenL1Bytes);  // the entry point pinned the sizes
      other_machine(l1);
      CHECK(truncation_errors(formed, surface, view) == pinned_errors);
    }
  }
  pin_eigen_blocking();
}
