// Truncated factorizations (ref/factorization/truncate.h): svd and power factors at K cut to
// K' < K agree with a rank-K' factorization (the relative error within 1e-6 absolute), their
// errors are exact (the residual of the kept terms), a target truncation is the cut computed
// here from the dense matrices and bit for bit FactorLightField's adaptive result (the two share
// cut_to_target, so the reference is what checks the rule), nmf target factors composed from
// the fixed ranks are the adaptive nmf result, and nmf or target-cut factors are refused.
#include "ref/factorization/truncate.h"
#include "ref/resampling/decomposition.h"
#include "synthetic_light_field.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <vector>

namespace {

using lfm::test::grid_field;
using lfm::test::factor_field;

// A truncated rank-K' row may differ from a direct rank-K' run by the solver's tolerance only:
// fast svd's top directions and power's first deflation steps are the same to far below this.
constexpr double kTruncatedVsDirect = 1e-6;

// ||F - surface view^T||_F of owner o, channel c, from the matrix itself.
double residual(const lfm::ResampledLightField& lf, const lfm::OwnerFactors& of, int o, int c) {
  const lfm::LightFieldMatrix m = lfm::light_field_matrix(lf, o);
  const Eigen::MatrixXd a = m.channel[c].cast<double>();
  const Eigen::MatrixXd approx = of.surface[c].cast<double>() * of.view[c].cast<double>().transpose();
  return (a - approx).norm();
}

// Exactly equal, the shapes first (Eigen's == on matrices of different shapes is undefined).
bool same(const Eigen::MatrixXf& a, const Eigen::MatrixXf& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && a == b;
}

// The adaptive cut of `full` worked out here, without truncation_errors, meets_target or
// cut_to_target: owner o's rank is the smallest k in [0, max_rank] whose first k terms meet the
// target, their residual measured on the dense matrix in double; rank 0 without views.
struct ReferenceCut {
  std::vector<int> rank;
  std::vector<std::array<double, lfm::kLightFieldChannels>> error;
  int capped = 0;
  double margin = 1;  // the closest any tested k came to the threshold, relative: ties are not tested
};

ReferenceCut reference_cut(const lfm::ResampledLightField& lf, const lfm::LightFieldFactors& full,
                           const lfm::RankTarget& target, int max_rank) {
  ReferenceCut ref;
  for (int o = 0; o < static_cast<int>(full.owners.size()); ++o) {
    const lfm::LightFieldMatrix m = lfm::light_field_matrix(lf, o);
    const lfm::OwnerFactors& of = full.owners[static_cast<std::size_t>(o)];
    std::array<double, lfm::kLightFieldChannels> e{};
    if (m.row_count() == 0 || m.column_count() == 0) {
      ref.rank.push_back(0);
      ref.error.push_back(e);
      continue;
    }
    double n2 = 0;
    for (int c = 0; c < lfm::kLightFieldChannels; ++c) n2 += m.channel[c].cast<double>().squaredNorm();
    const double entries = static_cast<double>(m.row_count()) * static_cast<double>(m.column_count());
    for (int k = 0;; ++k) {
      double e2 = 0;
      for (int c = 0; c < lfm::kLightFieldChannels; ++c) {
        const Eigen::MatrixXd u = of.surface[c].leftCols(k).cast<double>(), v = of.view[c].leftCols(k).cast<double>();
        e[c] = (m.channel[c].cast<double>() - u * v.transpose()).norm();
        e2 += e[c] * e[c];
      }
      // rel_error: sqrt(e2 / n2) <= value; psnr: 10 log10(1 / mse) >= value, mse = e2 / (3 entries).
      const bool rel = target.kind == lfm::RankTarget::Kind::rel_error;
      const double measure = rel ? std::sqrt(e2 / n2) : 10 * std::log10(3 * entries / e2);
      const bool met = rel ? measure <= target.value : measure >= target.value;
      ref.margin = std::min(ref.margin, std::abs(measure - target.value) / target.value);
      if (met || k == max_rank) {
        ref.rank.push_back(k);
        ref.error.push_back(e);
        ref.capped += !met;
        break;
      }
    }
  }
  return ref;
}

}  // namespace

TEST_CASE("truncated svd and power factors agree with a direct factorization at the lower rank") {
  const lfm::ResampledLightField lf = grid_field(lfm::Partition::vertex_centred, 0.8, 41, true);
  for (const lfm::factor::Method method : {lfm::factor::Method::svd, lfm::factor::Method::power}) {
    CAPTURE(static_cast<int>(method));
    const lfm::LightFieldFactors full = factor_field(lf, method, 4);
    const lfm::TruncationTable table = lfm::truncation_table(lf, full, 2);
    for (int k = 1; k <= 4; ++k) {
      CAPTURE(k);
      const lfm::LightFieldFactors cut = lfm::truncate_factors(full, table, k);
      const lfm::LightFieldFactors direct = factor_field(lf, method, k);
      CHECK(cut.rank == k);
      CHECK(std::abs(cut.rel_error - direct.rel_error) <= kTruncatedVsDirect);
      REQUIRE(cut.owners.size() == direct.owners.size());
      for (std::size_t o = 0; o < cut.owners.size(); ++o) {
        const lfm::OwnerFactors& of = cut.owners[o];
        CHECK(of.rank == k);
        for (int c = 0; c < lfm::kLightFieldChannels; ++c) {
          CHECK(of.surface[c].cols() == k);
          CHECK(of.view[c].cols() == k);
          CHECK(of.norm[c] == full.owners[o].norm[c]);
          // The error is that of the kept terms, computed from the matrix.
          CHECK(of.error[c] == doctest::Approx(residual(lf, of, static_cast<int>(o), c)).epsilon(1e-5));
        }
      }
      // The one-call form computes the same table.
      if (k == 2) CHECK(lfm::truncate_factors(lf, full, k, 1).rel_error == cut.rel_error);
    }
  }
}

TEST_CASE("a target truncation of the rank-K factors is the adaptive factorization at K") {
  const lfm::ResampledLightField lf = grid_field(lfm::Partition::vertex_centred, 0.8, 43, true);
  for (const lfm::factor::Method method : {lfm::factor::Method::svd, lfm::factor::Method::power}) {
    CAPTURE(static_cast<int>(method));
    const lfm::LightFieldFactors full = factor_field(lf, method, 4);
    const lfm::TruncationTable table = lfm::truncation_table(lf, full, 2);
    // Targets the rank-2 truncation meets on the whole: owners then need 1, 2 or more terms.
    const lfm::LightFieldFactors two = lfm::truncate_factors(full, table, 2);
    double err2 = 0, entries = 0;
    for (const lfm::OwnerFactors& of : two.owners)
      for (int c = 0; c < lfm::kLightFieldChannels; ++c) {
        err2 += of.error[c] * of.error[c];
        entries += static_cast<double>(of.surface[c].rows()) * static_cast<double>(of.view[c].rows());
      }
    const double psnr2 = 10 * std::log10(entries / err2);
    for (const lfm::RankTarget target : {lfm::rank_target_error(two.rel_error), lfm::rank_target_psnr(psnr2)}) {
      CAPTURE(lfm::to_string(target));
      // The rule, against the reference worked out from the dense matrices, at K = 4 and at a
      // lower cap (no owner above it).
      for (const int cap : {4, 2}) {
        CAPTURE(cap);
        const ReferenceCut ref = reference_cut(lf, full, target, cap);
        REQUIRE(ref.margin > 1e-9);  // no owner on the threshold: the reference is unambiguous
        const lfm::LightFieldFactors cut = lfm::truncate_factors(full, table, target, cap);
        CHECK(cut.rank == cap);
        CHECK(cut.target.kind == target.kind);
        CHECK(cut.capped == ref.capped);
        REQUIRE(cut.owners.size() == ref.rank.size());
        double n2 = 0, e2 = 0;
        int between = 0, empty = 0;
        for (std::size_t o = 0; o < cut.owners.size(); ++o) {
          const lfm::OwnerFactors& t = cut.owners[o];
          const lfm::OwnerFactors& of = full.owners[o];
          const int k = ref.rank[o];
          CHECK(t.rank == k);
          between += k > 0 && k < cap;
          empty += of.view[0].rows() == 0;
          for (int c = 0; c < lfm::kLightFieldChannels; ++c) {
            CHECK(same(t.surface[c], of.surface[c].leftCols(k)));
            CHECK(same(t.view[c], of.view[c].leftCols(k)));
            CHECK(t.error[c] == doctest::Approx(ref.error[o][c]).epsilon(1e-7));
            CHECK(t.norm[c] == (of.view[0].rows() == 0 ? 0.0 : of.norm[c]));
            CHECK(t.bound[c] == (of.view[0].rows() == 0 ? 0.0 : -1.0));
            n2 += t.norm[c] * t.norm[c];
            e2 += t.error[c] * t.error[c];
          }
        }
        CHECK(cut.rel_error == doctest::Approx(std::sqrt(e2 / n2)).epsilon(1e-12));
        CHECK(between > 0);  // the target chose: not every owner at the cap or empty
        CHECK(empty == 1);   // the blind vertex, at rank 0
        if (cap == 2) CHECK(ref.capped > 0);  // the lower cap binds
      }
      // The adaptive factorization at K makes the same cut from its own exact errors: bit for bit.
      lfm::FactorLightFieldOptions fo;
      fo.factor.method = method;
      fo.factor.rank = 4;
      fo.factor.compute_bound = false;
      fo.target = target;
      const lfm::LightFieldFactors direct = lfm::FactorLightField(lf, fo);
      const lfm::LightFieldFactors cut = lfm::truncate_factors(full, table, target, 4);
      CHECK(cut.rel_error == direct.rel_error);
      CHECK(cut.capped == direct.capped);
      REQUIRE(cut.owners.size() == direct.owners.size());
      for (std::size_t o = 0; o < cut.owners.size(); ++o) {
        CHECK(cut.owners[o].rank == direct.owners[o].rank);
        for (int c = 0; c < lfm::kLightFieldChannels; ++c) {
          CHECK(same(cut.owners[o].surface[c], direct.owners[o].surface[c]));
          CHECK(same(cut.owners[o].view[c], direct.owners[o].view[c]));
          CHECK(cut.owners[o].error[c] == direct.owners[o].error[c]);
          CHECK(cut.owners[o].norm[c] == direct.owners[o].norm[c]);
          CHECK(cut.owners[o].bound[c] == direct.owners[o].bound[c]);
        }
      }
    }
  }
}

TEST_CASE("nmf target factors composed from the fixed ranks are the adaptive factorization") {
  const lfm::ResampledLightField lf = grid_field(lfm::Partition::vertex_centred, 0.8, 53, true);
  std::vector<lfm::LightFieldFactors> fixed;
  for (int k = 1; k <= 3; ++k) fixed.push_back(factor_field(lf, lfm::factor::Method::nmf, k));
  const std::vector<const lfm::LightFieldFactors*> by_rank = {&fixed[0], &fixed[1], &fixed[2]};
  // A target between the rank-1 and rank-3 errors: owners need 1, 2 or 3 terms.
  const lfm::RankTarget target = lfm::rank_target_error(0.5 * (fixed[0].rel_error + fixed[2].rel_error));
  lfm::FactorLightFieldOptions fo;
  fo.factor.method = lfm::factor::Method::nmf;
  fo.factor.rank = 3;
  fo.factor.compute_bound = false;
  fo.factor.tol = 1e-4;  // factor_field's stopping rule
  fo.factor.max_iter = 200;
  fo.target = target;
  const lfm::LightFieldFactors direct = lfm::FactorLightField(lf, fo);
  const lfm::LightFieldFactors composed = lfm::compose_by_rank(by_rank, target);
  CHECK(composed.rel_error == doctest::Approx(direct.rel_error).epsilon(1e-12));
  CHECK(composed.capped == direct.capped);
  REQUIRE(composed.owners.size() == direct.owners.size());
  std::set<int> ranks;
  for (std::size_t o = 0; o < composed.owners.size(); ++o) {
    CHECK(composed.owners[o].rank == direct.owners[o].rank);
    ranks.insert(composed.owners[o].rank);
    for (int c = 0; c < lfm::kLightFieldChannels; ++c) {
      CHECK(composed.owners[o].surface[c] == direct.owners[o].surface[c]);
      CHECK(composed.owners[o].view[c] == direct.owners[o].view[c]);
    }
  }
  CHECK(ranks.size() >= 2);  // the target chose different ranks
  CHECK_THROWS_WITH(lfm::compose_by_rank({&fixed[1]}, target), doctest::Contains("not a fixed rank-1"));
}

TEST_CASE("truncate_factors refuses what it cannot cut") {
  const lfm::ResampledLightField lf = grid_field(lfm::Partition::vertex_centred, 0.8, 47);
  const lfm::LightFieldFactors nmf = factor_field(lf, lfm::factor::Method::nmf, 2);
  CHECK_THROWS_WITH(lfm::truncation_table(lf, nmf), doctest::Contains("not nested"));
  const lfm::LightFieldFactors svd = factor_field(lf, lfm::factor::Method::svd, 2);
  const lfm::TruncationTable table = lfm::truncation_table(lf, svd);
  CHECK_THROWS_WITH(lfm::truncate_factors(svd, table, 3), doctest::Contains("outside 1..2"));
  CHECK_THROWS_WITH(lfm::truncate_factors(svd, table, 0), doctest::Contains("outside 1..2"));
  lfm::LightFieldFactors cut = lfm::truncate_factors(svd, table, lfm::rank_target_error(0.5), 2);
  CHECK_THROWS_WITH(lfm::truncate_factors(cut, table, 1), doctest::Contains("already cut"));
  const lfm::ResampledLightField other = grid_field(lfm::Partition::vertex_centred, 0.8, 47, false, 4, 2);
  CHECK_THROWS_WITH(lfm::truncation_table(other, svd), doctest::Contains("another light field"));
}

TEST_CASE("light-field columns: MLS cells bit for bit the sum in slot order, and the truncation table's errors") {
  for (lfm::Partition p : {lfm::Partition::vertex_centred, lfm::Partition::triangle_centred}) {
    CAPTURE(static_cast<int>(p));
    // Size-8 triangles have 36 texels: four register tiles of 8 and a tail of 4 (size 4: one
    // tile and a tail of 2; size 2: the tail alone).
    lfm::ResampledLightField lf = grid_field(p, 0.9, 17);
    std::mt19937_64 g(29);
    // Every other cell an MLS cell of 4 to 7 slots with weights of either sign.
    for (lfm::ViewMap& map : lf.view_maps)
      for (std::size_t c = 1; c < map.blends.size(); c += 2) {
        lfm::CellBlend& b = map.blends[c];
        const int slots = 4 + static_cast<int>(g() % 4);
        b.slot.resize(slots);
        b.weight.resize(slots);
        for (int q = 0; q < slots; ++q) {
          b.slot[q] = static_cast<int>(g() % map.views.size());
          b.weight[q] = 2 * lfm::test::unit(g) - 0.5;
        }
      }
    long mls_entries = 0;
    for (int o = 0; o < lfm::matrix_count(lf); ++o) {
      const lfm::LightFieldMatrix m = lfm::light_field_matrix(lf, o);
      const lfm::LightFieldColumns columns(lf, o);
      REQUIRE(columns.rows() == m.row_count());
      REQUIRE(columns.cols() == m.column_count());
      const lfm::ViewMap& map = lf.view_maps[o];
      std::vector<float> col(static_cast<std::size_t>(columns.rows()));
      for (int ch = 0; ch < 3; ++ch)
        for (Eigen::Index c = 0; c < m.column_count(); ++c) {
          columns.column(ch, c, col.data());
          const lfm::CellBlend& b = map.blends[static_cast<std::size_t>(c)];
          for (Eigen::Index r = 0; r < m.row_count(); ++r) {
            const lfm::TriangleTexture& tex = lf.textures[m.rows[r].triangle];
            const int k = m.rows[r].texel;
            const double hat = p == lfm::Partition::vertex_centred
                                   ? lfm::hat_weight(lf, o, m.rows[r].triangle, k)
                                   : 1.0;
            // The documented entry: hat x the weighted sum in slot order, in double.
            double sum = 0;
            for (int q = 0; q < b.size(); ++q)
              sum += b.weight[q] * tex.texture(tex.slot_of(map.views[b.slot[q]]))[k * 3 + ch];
            const float want = static_cast<float>(hat * sum);
            CHECK(std::memcmp(&m.channel[ch](r, c), &want, sizeof(float)) == 0);
            CHECK(std::memcmp(&col[static_cast<std::size_t>(r)], &want, sizeof(float)) == 0);
            mls_entries += b.size() > 3;
          }
        }
    }
    CHECK(mls_entries > 1000);
    // The table, computed column by column, against the errors of the formed matrices.
    const lfm::LightFieldFactors full = factor_field(lf, lfm::factor::Method::svd, 3);
    const lfm::TruncationTable table = lfm::truncation_table(lf, full, 2);
    for (int o = 0; o < lfm::matrix_count(lf); ++o) {
      const lfm::LightFieldMatrix m = lfm::light_field_matrix(lf, o);
      for (int c = 0; c < 3; ++c) {
        if (m.row_count() == 0 || m.column_count() == 0) continue;
        CHECK(table.errors[o][c] ==
              lfm::truncation_errors(m.channel[c], full.owners[o].surface[c], full.owners[o].view[c]));
      }
    }
  }
}
