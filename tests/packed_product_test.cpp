// A product whose left factor is packed once (ref/factorization/packed_product.h) against
// Eigen's own `a * rhs` and `a.transpose() * rhs`: the same bits on shapes that cross every
// path Eigen picks (the coefficient-based product, GEMV, GEMM) and every kind of panel block
// (several along the depth, the rows and the columns), under the pinned blocking sizes.
#include "ref/base/eigen_blocking.h"
#include "ref/factorization/packed_product.h"

#include <doctest/doctest.h>

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <random>

using lfm::factor::detail::PackedLeftFactor;

namespace {

// Entries of both signs and of very different sizes, so that a different summation order
// shows in the last bits (equal magnitudes would often round alike).
Eigen::MatrixXd random_matrix(Eigen::Index rows, Eigen::Index cols, std::mt19937_64& g) {
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) {
      const double u = static_cast<double>(g() >> 11) * 0x1.0p-53;
      const int e = static_cast<int>(g() % 40) - 20;
      m(i, j) = std::ldexp(u - 0.5, e);
    }
  return m;
}

bool same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

struct Shape {
  Eigen::Index rows, depth, cols;  // L (rows x depth) times rhs (depth x cols)
};

// Products of L = A or Aᵀ: tiny ones (Eigen's coefficient-based product), one-column and
// one-row results (GEMV), odd row counts (the kernel's leftover rows), the nmf shapes of
// bench factor (1000 x 1024 by 1024 x K and its transpose, two depth panels), and shapes
// with several row panels (a long, shallow L) and several column panels (a wide rhs).
constexpr Shape kShapes[] = {
    {3, 4, 2},     {5, 7, 3},      {1, 40, 3},     {40, 30, 1},    {17, 9, 2},
    {33, 65, 3},   {301, 127, 4},  {999, 1024, 3}, {1000, 1024, 2}, {1024, 1000, 3},
    {1000, 257, 5}, {801, 1601, 3}, {100000, 64, 2}, {600, 900, 300}, {2400, 64, 9},
};

}  // namespace

TEST_CASE("PackedLeftFactor gives Eigen's bits for A x rhs and A-transpose x rhs") {
  lfm::pin_eigen_blocking();
  std::mt19937_64 g(20261225);
  int several_depth = 0, several_rows = 0, several_cols = 0, packed = 0, passed = 0;
  for (const Shape& s : kShapes)
    for (const bool transposed : {false, true}) {
      const Eigen::MatrixXd a = transposed ? random_matrix(s.depth, s.rows, g)
                                           : random_matrix(s.rows, s.depth, g);
      const PackedLeftFactor lhs(a, transposed, s.cols);
      if (lhs.packed()) {
        ++packed;
        several_depth += lhs.kc() < s.depth;
        several_rows += lhs.mc() < s.rows;
        several_cols += lhs.nc() < s.cols;
      }
      // Several right-hand sides per packing, as an iteration uses it.
      for (int step = 0; step < 2; ++step) {
        const Eigen::MatrixXd rhs = random_matrix(s.depth, s.cols, g);
        Eigen::MatrixXd want(s.rows, s.cols);
        if (transposed)
          want.noalias() = a.transpose() * rhs;
        else
          want.noalias() = a * rhs;
        Eigen::MatrixXd got(s.rows, s.cols);
        lhs.multiply(rhs, got);
        INFO("L " << s.rows << " x " << s.depth << (transposed ? " (transposed)" : "")
                  << ", rhs columns " << s.cols << ", step " << step);
        CHECK(same_bits(got, want));
        passed += same_bits(got, want);
      }
    }
  CHECK(passed == 2 * 2 * static_cast<int>(std::size(kShapes)));
  // The shapes reach each kind of blocking, or the test would not cover the loop.
  CHECK(packed >= 20);
  CHECK(several_depth >= 4);
  CHECK(several_rows >= 1);
  CHECK(several_cols >= 1);
}

TEST_CASE("PackedLeftFactor's result differs when the depth is summed in another order") {
  // The check above can fail: the same product with its depth cut in two halves, each half
  // summed and then added, is not the same bits as Eigen's order on these entries.
  lfm::pin_eigen_blocking();
  std::mt19937_64 g(7);
  const Eigen::MatrixXd a = random_matrix(1000, 1024, g), h = random_matrix(1024, 3, g);
  const PackedLeftFactor lhs(a, false, 3);
  Eigen::MatrixXd got(1000, 3);
  lhs.multiply(h, got);
  Eigen::MatrixXd halves(1000, 3);
  halves.noalias() = a.leftCols(300) * h.topRows(300);
  halves.noalias() += a.rightCols(724) * h.bottomRows(724);
  CHECK_FALSE(same_bits(got, halves));
  CHECK((got - halves).cwiseAbs().maxCoeff() < 1e-10 * got.cwiseAbs().maxCoeff());
}
