// The factored light-field matrix F = samples * blend (decomposition.h light_field_product) and
// the fast svd that multiplies by its two factors (factorization.h): against the assembled
// matrix (light_field_matrix) and the dense-input factorization, on random data (fixed seeds).
#include "ref/factorization/factor_detail.h"
#include "ref/factorization/factor_light_field.h"
#include "ref/factorization/factorization.h"
#include "ref/resampling/decomposition.h"
#include "synthetic_light_field.h"

#include <doctest/doctest.h>

#include <Eigen/SparseCore>

#include <cmath>
#include <cstdint>
#include <vector>

using namespace lfm;

namespace {

// light_field_matrix rounds each entry to float: samples * blend (double) may differ from it
// by half a float ulp of the entry plus the double sum's rounding.
constexpr double kFloatEntryTol = 1.0 / (1 << 23);
// The two paths run the same iteration from the same random start on matrices equal to
// rounding, with the stopping rule's default tol 1e-10: their rank-K reconstructions agree
// far below this wherever the spectrum has a gap at K (here: low rank plus small noise).
constexpr double kReconstructionTol = 1e-7;

// A random dense S (rows x views) with two zero rows, and a blend B (views x cells) with three
// weights per cell summing to 1, one view unused by every cell: S approximately rank `rank`
// plus noise, so the rank-K factorization is well defined. Noise 1e-1 leaves a residual that
// the expansion measures, 1e-7 one that the column blocks measure (kResidualExpansionFloor).
struct Product {
  Eigen::MatrixXd samples;
  Eigen::SparseMatrix<double> blend;
  Eigen::MatrixXd dense() const { return samples * blend; }
};

Product random_product(Eigen::Index rows, Eigen::Index views, Eigen::Index cells, int rank,
                       std::uint64_t seed, double noise = 1e-3) {
  factor::detail::Rng rng(seed);
  Product p;
  const Eigen::MatrixXd left = rng.normal_matrix(rows, rank), right = rng.normal_matrix(rank, views);
  p.samples = left * right + noise * rng.normal_matrix(rows, views);
  p.samples.row(1).setZero();
  p.samples.row(rows - 2).setZero();
  std::vector<Eigen::Triplet<double>> w;
  for (Eigen::Index c = 0; c < cells; ++c) {
    const double a = rng.uniform(), b = rng.uniform() * (1 - a);
    const int s0 = static_cast<int>(rng.uniform() * static_cast<double>(views - 1));
    const int s1 = (s0 + 1) % static_cast<int>(views - 1), s2 = (s0 + 2) % static_cast<int>(views - 1);
    w.emplace_back(s0, static_cast<int>(c), a);
    w.emplace_back(s1, static_cast<int>(c), b);
    w.emplace_back(s2, static_cast<int>(c), 1 - a - b);
  }
  p.blend.resize(views, cells);  // the last view is never used
  p.blend.setFromTriplets(w.begin(), w.end());
  return p;
}

double relative_difference(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / b.norm();
}

void check_same_factorization(const factor::Factorization& got, const factor::Factorization& want) {
  REQUIRE(got.surface.rows() == want.surface.rows());
  REQUIRE(got.view.rows() == want.view.rows());
  CHECK(relative_difference(got.reconstruction(), want.reconstruction()) < kReconstructionTol);
  CHECK(std::abs(got.diag.rel_error - want.diag.rel_error) < kReconstructionTol);
  // The residual itself to 1e-6 of itself, whichever way it was measured.
  CHECK(std::abs(got.diag.rel_error - want.diag.rel_error) <= 1e-6 * want.diag.rel_error);
  CHECK(std::abs(got.diag.norm - want.diag.norm) <= kReconstructionTol * want.diag.norm);
  CHECK(got.diag.converged == want.diag.converged);
  CHECK(got.diag.fallback == want.diag.fallback);
  for (std::size_t t = 0; t < want.term_energy.size(); ++t)
    CHECK(std::abs(got.term_energy[t] - want.term_energy[t]) < kReconstructionTol);
}

}  // namespace

TEST_CASE("light_field_product: samples x blend is light_field_matrix, rows and columns the same") {
  for (Partition p : {Partition::vertex_centred, Partition::triangle_centred}) {
    const ResampledLightField lf = test::grid_field(p, 1.0, 11, true);
    for (int o = 0; o < matrix_count(lf); ++o) {
      const LightFieldMatrix m = light_field_matrix(lf, o);
      const LightFieldProduct f = light_field_product(lf, o);
      CHECK(f.owner == o);
      CHECK(f.columns == m.columns);
      REQUIRE(f.rows.size() == m.rows.size());
      for (std::size_t r = 0; r < m.rows.size(); ++r) {
        CHECK(f.rows[r].triangle == m.rows[r].triangle);
        CHECK(f.rows[r].texel == m.rows[r].texel);
        CHECK(f.rows[r].hat == m.rows[r].hat);
      }
      CHECK(f.blend.rows() == static_cast<Eigen::Index>(lf.view_maps[o].views.size()));
      for (int c = 0; c < kLightFieldChannels; ++c) {
        const Eigen::MatrixXd formed = f.samples[c] * f.blend;
        REQUIRE(formed.rows() == m.channel[c].rows());
        REQUIRE(formed.cols() == m.channel[c].cols());
        const Eigen::MatrixXd want = m.channel[c].cast<double>();
        CHECK(((formed - want).cwiseAbs().array() <= kFloatEntryTol * want.cwiseAbs().array() +
                                                         1e-300).all());
      }
    }
  }
}

TEST_CASE("fast svd on samples x blend equals the fast svd of the formed matrix") {
  // Sizes like a bunny vertex at N = 16 (scaled down): more cells than views.
  struct Shape { Eigen::Index rows, views, cells; int rank, k; };
  for (const Shape& s : {Shape{300, 40, 90, 5, 3}, Shape{120, 30, 60, 2, 1}, Shape{200, 12, 50, 4, 4}}) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      const Product p = random_product(s.rows, s.views, s.cells, s.rank, seed, seed == 1 ? 1e-7 : 1e-1);
      factor::FactorOptions o;
      o.rank = s.k;
      const factor::Factorization got = factor::factorize(p.samples, p.blend, o);
      const factor::Factorization want = factor::factorize(p.dense(), o);
      check_same_factorization(got, want);
      CHECK(got.diag.solver == "fast");
      CHECK(got.diag.iterations == want.diag.iterations);
      // Structural zeros: the zero sample rows are zero rows of F, exactly zero in the factors.
      CHECK(got.surface.row(1).isZero(0));
      CHECK(got.surface.row(s.rows - 2).isZero(0));
      // The bound is computed (from the formed matrix) when asked.
      CHECK(std::abs(got.diag.eckart_young_bound - want.diag.eckart_young_bound) < 1e-12);
    }
  }
}

TEST_CASE("product input: other methods, tiny matrices, extreme scales and bad input") {
  const Product p = random_product(80, 10, 30, 3, 7);
  // nmf, power and the dense solver factorize the formed matrix: the very same bits.
  for (auto [m, solver] : {std::pair{factor::Method::nmf, factor::SvdSolver::fast},
                           std::pair{factor::Method::power, factor::SvdSolver::fast},
                           std::pair{factor::Method::svd, factor::SvdSolver::dense}}) {
    factor::FactorOptions o;
    o.method = m;
    o.solver = solver;
    o.rank = 2;
    const factor::Factorization got = factor::factorize(p.samples, p.blend, o);
    const factor::Factorization want = factor::factorize(p.dense(), o);
    CHECK(got.surface == want.surface);
    CHECK(got.view == want.view);
  }
  factor::FactorOptions o;
  o.rank = 2;
  // min(rows, cols) <= K + 1: the dense fallback, said the same way.
  const Product tiny = random_product(80, 10, 3, 2, 8);
  check_same_factorization(factor::factorize(tiny.samples, tiny.blend, o),
                           factor::factorize(tiny.dense(), o));
  // 1e-300 and 1e+300: the exact power-of-two scaling keeps both finite and equal to unit scale.
  const factor::Factorization unit = factor::factorize(p.samples, p.blend, o);
  for (double scale : {1e-300, 1e300}) {
    const factor::Factorization f = factor::factorize(Eigen::MatrixXd(p.samples * scale), p.blend, o);
    CHECK(f.surface.allFinite());
    CHECK(relative_difference(f.surface, unit.surface) < 1e-12);
    CHECK(std::abs(f.diag.rel_error - unit.diag.rel_error) < 1e-12);
  }
  // The zero matrix.
  const factor::Factorization z =
      factor::factorize(Eigen::MatrixXd::Zero(80, 10), p.blend, o);
  CHECK(z.surface.isZero(0));
  CHECK(z.diag.rel_error == 0);
  // A NaN in a sample is refused like the dense input's (naming A's entry).
  Eigen::MatrixXd bad = p.samples;
  bad(3, 0) = std::nan("");
  CHECK_THROWS_AS(factor::factorize(bad, p.blend, o), std::invalid_argument);
  CHECK_THROWS_AS(factor::factorize(p.samples, Eigen::SparseMatrix<double>(9, 30), o),
                  std::invalid_argument);
}

TEST_CASE("FactorLightField (factored matrices) matches factorizing every assembled matrix") {
  const ResampledLightField lf = test::grid_field(Partition::vertex_centred, 0.8, 5, true);
  const LightFieldFactors got = test::factor_field(lf, factor::Method::svd, 2);
  for (int o = 0; o < matrix_count(lf); ++o) {
    const LightFieldMatrix m = light_field_matrix(lf, o);
    for (int c = 0; c < kLightFieldChannels; ++c) {
      const OwnerFactors& of = got.owners[o];
      if (m.column_count() == 0) {
        CHECK(of.view[c].rows() == 0);
        continue;
      }
      factor::FactorOptions fo;
      fo.rank = 2;
      fo.compute_bound = false;
      const factor::Factorization want = factor::factorize(m.channel[c], fo);
      const Eigen::MatrixXd rec = of.surface[c].cast<double>() * of.view[c].cast<double>().transpose();
      // Float factors and a float-rounded matrix: agreement to float precision.
      CHECK(relative_difference(rec, want.reconstruction()) < 1e-5);
      CHECK(std::abs(of.norm[c] - want.diag.norm) < 1e-5 * want.diag.norm);
      CHECK(std::abs(of.error[c] - want.diag.rel_error * want.diag.norm) < 1e-5 * want.diag.norm);
    }
  }
}
