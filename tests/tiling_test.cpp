// TileToImage (tiling.h): the block fill rule of the surface atlases, the border rule of the
// view tiles, the RGB_SCALE choice, and whole bundles made from hand-made light fields: the
// scale rule (stored bytes reproduce surface x view within the quantization bound), the sign
// split, the pass plan and the atlas layout.
#include "ref/bundle/tiling.h"
#include "ref/factorization/factor_light_field.h"
#include "ref/resampling/decomposition.h"
#include "ref/resampling/resampling.h"
#include "ref/resampling/view_resampling.h"
#include "ref/scene/frames.h"
#include "synthetic_light_field.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

using lfm::test::factor_field;
using lfm::test::grid_field;
using lfm::test::unit;

// One stored byte is round(255 v): it is within half a step of v (v in [0, 1]).
constexpr double kHalfStep = 0.5 / 255;
// Float atlas values are doubles rounded once to float (relative 2^-24); the values here stay
// below 8 in magnitude (extrapolated hypotenuse texels of factors up to ~2), so 8 * 2^-24 ~
// 5e-7 covers them; 1e-6 leaves room for the double sums of the extrapolation.
constexpr double kFloatValueTol = 1e-6;

float value_at(const lfm::Atlas& a, int x, int y, int c) {
  return a.values[(static_cast<std::size_t>(y) * a.width + x) * 3 + c];
}
int byte_at(const lfm::Atlas& a, int x, int y, int c) {
  return a.rgb[(static_cast<std::size_t>(y) * a.width + x) * 3 + c];
}
// The signed value a term stores at a texel: positive part minus negative part.
double signed_value(const std::array<lfm::Atlas, 2>& parts, int x, int y, int c) {
  double v = 0;
  if (parts[0].present()) v += value_at(parts[0], x, y, c);
  if (parts[1].present()) v -= value_at(parts[1], x, y, c);
  return v;
}
int signed_byte(const std::array<lfm::Atlas, 2>& parts, int x, int y, int c) {
  int v = 0;
  if (parts[0].present()) v += byte_at(parts[0], x, y, c);
  if (parts[1].present()) v -= byte_at(parts[1], x, y, c);
  return v;
}

// Everything a check needs about one factorized owner: per (term, channel) the maxima a, b of
// the surface and view columns and the documented factor scales alpha, beta.
struct OwnerScales {
  std::vector<double> a, b, alpha, beta;  // index k * 3 + c
};

std::vector<OwnerScales> owner_scales(const lfm::LightFieldFactors& f, const lfm::Bundle& b) {
  std::vector<OwnerScales> out(f.owners.size());
  for (std::size_t o = 0; o < f.owners.size(); ++o) {
    OwnerScales& s = out[o];
    for (int k = 0; k < f.rank; ++k)
      for (int c = 0; c < 3; ++c) {
        const auto& of = f.owners[o];
        double a = 0, bb = 0;
        if (of.surface[c].rows() > 0 && of.view[c].rows() > 0) {
          a = of.surface[c].col(k).cwiseAbs().maxCoeff();
          bb = of.view[c].col(k).cwiseAbs().maxCoeff();
        }
        const double sk = b.terms[k].rgb_scale;
        s.a.push_back(a);
        s.b.push_back(bb);
        s.alpha.push_back(a > 0 && bb > 0 ? std::sqrt(bb / (a * sk)) : 0);
        s.beta.push_back(a > 0 && bb > 0 ? std::sqrt(a / (bb * sk)) : 0);
      }
  }
  return out;
}

// Row of (triangle, texel) in owner o's matrix, from decomposition.h's row map.
std::map<std::pair<int, int>, int> row_map(const lfm::ResampledLightField& lf, int owner) {
  std::map<std::pair<int, int>, int> m;
  const std::vector<lfm::MatrixRow> rows = lfm::matrix_rows(lf, owner);
  for (std::size_t r = 0; r < rows.size(); ++r) m[{rows[r].triangle, rows[r].texel}] = static_cast<int>(r);
  return m;
}

int slot_owner(const lfm::ResampledLightField& lf, int t, int j) {
  return lf.partition == lfm::Partition::vertex_centred ? lf.mesh.triangles[t][j] : t;
}

}  // namespace

TEST_CASE("block_texel_source: every texel of the (S + 2)^2 block for S = 2, 3, 4") {
  // Hand-made from the rule of tiling.h: "ij" = the texel (i, j) itself or the nearest one
  // (clamp to [0, S - 1], then lower the larger coordinate until i + j <= S - 1); "h" = the
  // hypotenuse extrapolation V(i-1, j) + V(i, j-1) - V(i-1, j-1). Rows j = -1 .. S, columns
  // i = -1 .. S.
  const std::map<int, std::vector<std::string>> tables = {
      {2, {"00 00 10 10",  //
           "00 00 10 10",  //
           "01 01 h 01",   //
           "01 01 01 01"}},
      {3, {"00 00 10 20 20",  //
           "00 00 10 20 20",  //
           "01 01 11 h 11",   //
           "02 02 h 11 11",   //
           "02 02 11 11 11"}},
      {4, {"00 00 10 20 30 30",  //
           "00 00 10 20 30 30",  //
           "01 01 11 21 h 21",   //
           "02 02 12 h 12 12",   //
           "03 03 h 12 12 12",   //
           "03 03 12 12 12 12"}},
  };
  for (const auto& [S, rows] : tables) {
    REQUIRE(rows.size() == static_cast<std::size_t>(S + 2));
    int extrapolated = 0;
    for (int j = -1; j <= S; ++j) {
      std::istringstream in(rows[j + 1]);
      for (int i = -1; i <= S; ++i) {
        std::string cell;
        in >> cell;
        REQUIRE_FALSE(in.fail());
        INFO("S = " << S << ", block texel (" << i << ", " << j << ")");
        const lfm::BlockTexelSource src = lfm::block_texel_source(i, j, S);
        if (cell == "h") {
          ++extrapolated;
          REQUIRE(src.count == 3);
          CHECK(src.texel[0] == lfm::texel_index(i - 1, j, S));
          CHECK(src.texel[1] == lfm::texel_index(i, j - 1, S));
          CHECK(src.texel[2] == lfm::texel_index(i - 1, j - 1, S));
          CHECK(src.weight[0] == 1.0f);
          CHECK(src.weight[1] == 1.0f);
          CHECK(src.weight[2] == -1.0f);
        } else {
          REQUIRE(cell.size() == 2);
          const int si = cell[0] - '0', sj = cell[1] - '0';
          REQUIRE(src.count == 1);
          CHECK(src.texel[0] == lfm::texel_index(si, sj, S));
          CHECK(src.weight[0] == 1.0f);
          // Texels of the triangle are their own source.
          if (i >= 0 && j >= 0 && i + j <= S - 1) CHECK((si == i && sj == j));
        }
        // Every source is a texel of the triangle, and the weights sum to 1 (constants stay).
        float sum = 0;
        for (int q = 0; q < src.count; ++q) {
          const auto ij = lfm::texel_coords(src.texel[q], S);
          CHECK(ij[0] >= 0);
          CHECK(ij[1] >= 0);
          CHECK(ij[0] + ij[1] <= S - 1);
          sum += src.weight[q];
        }
        CHECK(sum == 1.0f);
      }
    }
    CHECK(extrapolated == S - 1);  // the texels (i, S - i), i = 1 .. S - 1
  }
}

namespace {

// GL bilinear filtering with clamp-to-edge (GL 4.6 section 8.14.2): u = s W - 1/2, the four
// texels around it weighted by the fractions. In double: the reference of the block rule.
double gl_bilinear(const std::vector<double>& tex, int W, int H, double s, double t) {
  const double u = s * W - 0.5, v = t * H - 0.5;
  const double fu = std::floor(u), fv = std::floor(v), au = u - fu, av = v - fv;
  auto at = [&](double x, double y) {
    const int xi = std::clamp(static_cast<int>(x), 0, W - 1), yi = std::clamp(static_cast<int>(y), 0, H - 1);
    return tex[static_cast<std::size_t>(yi) * W + xi];
  };
  return (1 - av) * ((1 - au) * at(fu, fv) + au * at(fu + 1, fv)) +
         av * ((1 - au) * at(fu, fv + 1) + au * at(fu + 1, fv + 1));
}

}  // namespace

TEST_CASE("bilinear filtering of a filled block reproduces a linear function up to and on the hypotenuse") {
  // A function linear over the texel triangle, f(i, j) = c0 + c1 i + c2 j (linear in the
  // barycentrics too), is written to the triangle's texels; the block rule fills the rest.
  // Sampled at texture coordinates made as render.h makes them (texel (0, 0) of the block at
  // (bx + 0.5) / W), bilinear filtering must give f at every point of the closed triangle.
  // Only double rounding of s W - 1/2 separates them (~1e-15 of the values).
  constexpr double kTol = 1e-9;
  constexpr double kSentinel = 1e6;  // texels outside the block: any real weight on them shows
  std::mt19937_64 g(20240611);
  for (int S : {2, 3, 4, 5, 8, 16, 33}) {
    const int bx = 2, by = 1, W = S + 5, H = S + 4;  // block spans [bx - 1, bx + S]
    const double c0 = 2 * unit(g) - 1, c1 = 2 * unit(g) - 1, c2 = 2 * unit(g) - 1;
    auto f = [&](double i, double j) { return c0 + c1 * i + c2 * j; };
    std::vector<double> tex(static_cast<std::size_t>(W) * H, kSentinel);
    std::vector<double> nearest_only = tex;  // the same block with "nearest" on the hypotenuse
    for (int j = -1; j <= S; ++j)
      for (int i = -1; i <= S; ++i) {
        const lfm::BlockTexelSource src = lfm::block_texel_source(i, j, S);
        double v = 0;
        for (int q = 0; q < src.count; ++q) {
          const auto ij = lfm::texel_coords(src.texel[q], S);
          v += src.weight[q] * f(ij[0], ij[1]);
        }
        const std::size_t idx = static_cast<std::size_t>(by + j) * W + bx + i;
        tex[idx] = v;
        const auto ij0 = lfm::texel_coords(src.texel[0], S);
        nearest_only[idx] = f(ij0[0], ij0[1]);
      }
    auto sample = [&](const std::vector<double>& t, double x, double y) {
      return gl_bilinear(t, W, H, (bx + x + 0.5) / W, (by + y + 0.5) / H);
    };
    std::vector<std::array<double, 2>> points = {{0, 0}, {S - 1.0, 0}, {0, S - 1.0}};
    for (int n = 0; n < 400; ++n) {  // inside
      double x = unit(g) * (S - 1), y = unit(g) * (S - 1);
      if (x + y > S - 1) {
        x = S - 1 - x;
        y = S - 1 - y;
      }
      points.push_back({x, y});
    }
    for (int n = 0; n < 100; ++n) {  // on the hypotenuse and on the two legs
      const double a = unit(g) * (S - 1);
      points.push_back({a, S - 1 - a});
      points.push_back({a, 0});
      points.push_back({0, a});
    }
    double worst = 0;
    for (const auto& p : points) {
      const double got = sample(tex, p[0], p[1]);
      worst = std::max(worst, std::abs(got - f(p[0], p[1])));
      INFO("S = " << S << " at (" << p[0] << ", " << p[1] << ")");
      REQUIRE(std::abs(got - f(p[0], p[1])) <= kTol);
    }
    INFO("S = " << S << ": worst error " << worst);
    CHECK(worst <= kTol);
    // Without the extrapolation the hypotenuse between texel centres is wrong whenever the
    // function has a slope across it (c1 + c2 != 0), which shows the rule is what makes it work.
    if (S >= 2 && std::abs(c1 + c2) > 1e-3) {
      const double mid = (S - 1) / 2.0 + 0.25;  // not at a texel centre
      CHECK(std::abs(sample(nearest_only, mid, S - 1 - mid) - f(mid, S - 1 - mid)) > 1e-4);
    }
  }
}

TEST_CASE("view_tile_sources: used cells are themselves, the rest take the nearest used cell") {
  for (int N : {8, 16}) {
    const int T = N + 2;
    const std::vector<int> used = lfm::used_view_cells(N);
    const std::vector<int> src = lfm::view_tile_sources(N);
    REQUIRE(src.size() == static_cast<std::size_t>(T) * T);
    int self = 0;
    for (int v = 0; v < T; ++v)
      for (int u = 0; u < T; ++u) {
        const int i = u - 1, j = v - 1, s = src[v * T + u];
        INFO("N = " << N << ", tile texel (" << u << ", " << v << ")");
        REQUIRE(s >= 0);
        REQUIRE(s < static_cast<int>(used.size()));
        const bool in_grid = i >= 0 && j >= 0 && i < N && j < N;
        if (in_grid && lfm::view_cell_used(j * N + i, N)) {
          CHECK(used[s] == j * N + i);
          ++self;
          continue;
        }
        // Brute force: smallest squared distance between cell centres, ties to the lower
        // column (= lower cell index, columns are ascending cells).
        long best = -1;
        int best_k = -1;
        for (std::size_t k = 0; k < used.size(); ++k) {
          const long di = used[k] % N - i, dj = used[k] / N - j, d = di * di + dj * dj;
          if (best < 0 || d < best) {
            best = d;
            best_k = static_cast<int>(k);
          }
        }
        CHECK(s == best_k);
      }
    CHECK(self == static_cast<int>(used.size()));
  }
  // By hand, N = 8: cell (1, 0) (centre (-0.625, -0.875), outside the disk) has two used
  // neighbours at distance 1, cells (2, 0) (index 2) and (1, 1) (index 9): the lower wins.
  const std::vector<int> used8 = lfm::used_view_cells(8);
  const std::vector<int> src8 = lfm::view_tile_sources(8);
  REQUIRE(!lfm::view_cell_used(1, 8));
  REQUIRE(lfm::view_cell_used(2, 8));
  REQUIRE(lfm::view_cell_used(9, 8));
  CHECK(used8[src8[1 * 10 + 2]] == 2);
  // The border texel below cell (4, 0) takes cell (4, 0); the tile corner takes cell (1, 1).
  CHECK(used8[src8[0 * 10 + 5]] == 4);
  CHECK(used8[src8[0]] == 9);
}

TEST_CASE("rgb_scale_for: the smallest of 1, 2, 4 that covers the product") {
  CHECK(lfm::rgb_scale_for(0) == 1);
  CHECK(lfm::rgb_scale_for(0.5) == 1);
  CHECK(lfm::rgb_scale_for(1) == 1);
  CHECK(lfm::rgb_scale_for(std::nextafter(1.0, 2.0)) == 2);
  CHECK(lfm::rgb_scale_for(2) == 2);
  CHECK(lfm::rgb_scale_for(std::nextafter(2.0, 3.0)) == 4);
  CHECK(lfm::rgb_scale_for(4) == 4);
  CHECK(lfm::rgb_scale_for(5) == 4);  // above 4: clipped, the largest scale
}

TEST_CASE("TileToImage: stored bytes times RGB_SCALE reproduce surface x view within the quantization bound") {
  // Bound. With G/255 = alpha g + e_G and H/255 = beta h + e_H, |e| <= 1/510 (one rounding to
  // 8 bits of a value in [0, 1]) and s alpha beta = 1:
  //   |s (G/255)(H/255) - g h| <= s (|alpha g| + |beta h|) / 510 + s / 510^2,
  // where |alpha g|, |beta h| <= sqrt(a b / s) <= 1 unless the term is clipped.
  // gain 0.3: products below 1 (scale 1); gain 3: term 0 needs scale 4 (a b up to ~3).
  for (double gain : {0.3, 3.0}) {
    const lfm::ResampledLightField lf = grid_field(lfm::Partition::vertex_centred, gain, 5, true);
    const lfm::VertexFrames frames = lfm::GenVerInfo(lf.mesh);
    const lfm::LightFieldFactors f = factor_field(lf, lfm::factor::Method::svd, 2);
    const lfm::Bundle b = lfm::TileToImage(lf, frames, f);
    INFO("gain " << gain);
    REQUIRE(b.terms.size() == 2);
    CHECK(b.method == "svd");
    CHECK(b.rank == 2);
    CHECK(b.slots == 3);
    CHECK(b.partition == "vertex-centred");
    CHECK(b.factor_rel_error == f.rel_error);
    CHECK(b.frames.size() == lf.mesh.vertices.size());
    const std::vector<OwnerScales> sc = owner_scales(f, b);

    // RGB_SCALE: the smallest of 1, 2, 4 covering every owner's and channel's a b.
    for (int k = 0; k < 2; ++k) {
      double max_ab = 0;
      for (const OwnerScales& s : sc)
        for (int c = 0; c < 3; ++c) max_ab = std::max(max_ab, s.a[k * 3 + c] * s.b[k * 3 + c]);
      const int s = b.terms[k].rgb_scale;
      CHECK(max_ab <= s);
      if (s > 1) CHECK(max_ab > s / 2);
      CHECK(s == lfm::rgb_scale_for(max_ab));
      if (k == 0) CHECK(s == (gain == 3.0 ? 4 : 1));
    }

    const std::vector<int> used = lfm::used_view_cells(lf.view_resolution);
    const std::vector<int> tile_src = lfm::view_tile_sources(lf.view_resolution);
    const int tile = lf.view_resolution + 2;
    double worst_ratio = 0;
    std::size_t products = 0;
    for (int o = 0; o < static_cast<int>(f.owners.size()); ++o) {
      const auto& of = f.owners[o];
      const auto rows = row_map(lf, o);
      const auto [tx, ty] = b.view_tiles[o];
      for (int k = 0; k < 2; ++k) {
        const lfm::BundleTerm& term = b.terms[k];
        const double s = term.rgb_scale;
        for (int c = 0; c < 3; ++c) {
          const double alpha = sc[o].alpha[k * 3 + c], beta = sc[o].beta[k * 3 + c];
          // The view tile: every texel is beta times its source cell's factor; an owner
          // without views has a zero tile.
          double view_peak = 0;
          for (int v = 0; v < tile; ++v)
            for (int u = 0; u < tile; ++u) {
              const double want = of.view[c].rows() > 0 ? beta * of.view[c](tile_src[v * tile + u], k) : 0.0;
              CHECK(std::abs(signed_value(term.view, tx + u, ty + v, c) - want) <= kFloatValueTol);
              CHECK(std::abs(want) <= 1 + kFloatValueTol);  // a factor value: never clipped
              CHECK(std::abs(signed_byte(term.view, tx + u, ty + v, c) / 255.0 - want) <= kHalfStep + kFloatValueTol);
              view_peak = std::max(view_peak, std::abs(want));
            }
          // The owner's surface blocks; inside the triangle, alpha times its row's factor.
          double surface_peak = 0;
          for (int t = 0; t < static_cast<int>(lf.mesh.triangles.size()); ++t)
            for (int j = 0; j < 3; ++j) {
              if (slot_owner(lf, t, j) != o) continue;
              const int S = b.triangle_size[t];
              const auto [bx, by] = b.surface_blocks[t][j];
              for (int jj = -1; jj <= S; ++jj)
                for (int ii = -1; ii <= S; ++ii) {
                  const lfm::BlockTexelSource src = lfm::block_texel_source(ii, jj, S);
                  double want = 0;
                  for (int q = 0; q < src.count; ++q)
                    want += src.weight[q] * alpha * of.surface[c](rows.at({t, src.texel[q]}), k);
                  CHECK(std::abs(signed_value(term.surface, bx + ii, by + jj, c) - want) <= kFloatValueTol);
                  // Bytes: the clamped value to half a step. Factor values (the triangle's
                  // texels and their copies) stay in [-1, 1]; an extrapolated hypotenuse
                  // texel may not (it is then clipped like any value past 1).
                  const double clamped = std::clamp(want, -1.0, 1.0);
                  CHECK(std::abs(signed_byte(term.surface, bx + ii, by + jj, c) / 255.0 - clamped) <= kHalfStep + kFloatValueTol);
                  if (src.count == 1) CHECK(std::abs(want) <= 1 + kFloatValueTol);
                  if (ii >= 0 && jj >= 0 && ii + jj <= S - 1) surface_peak = std::max(surface_peak, std::abs(want));
                }
              if (of.view[c].rows() == 0) continue;
              // Products over the triangle's texels and every used cell.
              for (int jj = 0; jj < S; ++jj)
                for (int ii = 0; ii + jj <= S - 1; ++ii) {
                  const double gk = of.surface[c](rows.at({t, lfm::texel_index(ii, jj, S)}), k);
                  const int G = signed_byte(term.surface, bx + ii, by + jj, c);
                  for (std::size_t col = 0; col < used.size(); ++col) {
                    const double hk = of.view[c](static_cast<Eigen::Index>(col), k);
                    const int H = signed_byte(term.view, tx + 1 + used[col] % lf.view_resolution,
                                              ty + 1 + used[col] / lf.view_resolution, c);
                    const double got = s * (G / 255.0) * (H / 255.0);
                    const double bound = s * (std::abs(alpha * gk) + std::abs(beta * hk)) * kHalfStep +
                                         s * kHalfStep * kHalfStep + kFloatValueTol;
                    const double err = std::abs(got - gk * hk);
                    worst_ratio = std::max(worst_ratio, err / bound);
                    ++products;
                    if (err > bound) {
                      INFO("owner " << o << " term " << k << " channel " << c << " triangle " << t);
                      CHECK(err <= bound);
                    }
                  }
                }
            }
          // Both factors peak at sqrt(a b / s) (the 8 bits are spent equally).
          if (sc[o].a[k * 3 + c] > 0 && sc[o].b[k * 3 + c] > 0) {
            const double peak = std::sqrt(sc[o].a[k * 3 + c] * sc[o].b[k * 3 + c] / s);
            CHECK(surface_peak == doctest::Approx(peak).epsilon(1e-6));
            CHECK(view_peak == doctest::Approx(peak).epsilon(1e-6));
            CHECK(peak <= 1 + 1e-12);
          } else {
            CHECK(view_peak == 0);
            CHECK(surface_peak == 0);
          }
        }
      }
    }
    MESSAGE("gain " << gain << ": " << products << " products, worst error / bound " << worst_ratio);
    CHECK(products > 10000);
    CHECK(worst_ratio <= 1);
    // The sign split: a texel is in at most one part; bytes are the clamped rounded values.
    for (const lfm::BundleTerm& term : b.terms)
      for (const auto* parts : {&term.surface, &term.view}) {
        REQUIRE((*parts)[0].present());
        if (!(*parts)[1].present()) continue;
        for (std::size_t i = 0; i < (*parts)[0].values.size(); ++i) {
          CHECK(((*parts)[0].values[i] == 0 || (*parts)[1].values[i] == 0));
          CHECK((*parts)[0].values[i] >= 0);
          CHECK((*parts)[1].values[i] >= 0);
        }
      }
  }
}

TEST_CASE("TileToImage: a term whose products exceed 4 is clipped at scale 4 and counted") {
  const lfm::ResampledLightField lf = grid_field(lfm::Partition::vertex_centred, 12.0, 9);
  const lfm::LightFieldFactors f = factor_field(lf, lfm::factor::Method::svd, 1);
  const lfm::Bundle b = lfm::TileToImage(lf, lfm::GenVerInfo(lf.mesh), f);
  CHECK(b.terms[0].rgb_scale == 4);
  CHECK(b.clamped_values > 0);
  for (int s = 0; s < 2; ++s)
    for (const lfm::Atlas* a : {&b.terms[0].surface[s], &b.terms[0].view[s]})
      if (a->present()) CHECK(*std::max_element(a->rgb.begin(), a->rgb.end()) == 255);
}

// The clipped-value counters, recounted from the unclipped float atlases: every factor value
// (block texels i + j <= S - 1, used view cells) and every hypotenuse extrapolation (block
// texels with more than one source) beyond [-1, 1]; copies (gutters, view borders) repeat a
// counted value and are not counted again.
TEST_CASE("TileToImage: clamped_values and clamped_extrapolated count exactly the clipped values of each kind") {
  constexpr double kSlack = 1e-6;  // tiling.cpp's kClipSlack: float rounding of a value at 1
  for (double gain : {0.3, 3.0, 12.0}) {
    INFO("gain " << gain);
    const lfm::ResampledLightField lf = grid_field(lfm::Partition::vertex_centred, gain, 9);
    const lfm::LightFieldFactors f = factor_field(lf, lfm::factor::Method::svd, 2);
    const lfm::Bundle b = lfm::TileToImage(lf, lfm::GenVerInfo(lf.mesh), f);
    auto clipped = [&](const std::array<lfm::Atlas, 2>& parts, int x, int y, int c) {
      const double v = signed_value(parts, x, y, c);
      return v > 1 + kSlack || v < -1 - kSlack;
    };
    int own = 0, extrapolated = 0;
    for (const lfm::BundleTerm& term : b.terms) {  // absent parts read as 0 (signed_value)
      for (std::size_t t = 0; t < b.triangle_size.size(); ++t) {
        const int S = b.triangle_size[t];
        for (int j = 0; j < b.slots; ++j) {
          const auto [bx, by] = b.surface_blocks[t][j];
          for (int jj = -1; jj <= S; ++jj)
            for (int ii = -1; ii <= S; ++ii) {
              const bool is_own = ii >= 0 && jj >= 0 && ii + jj <= S - 1;
              const bool is_extrapolated = !is_own && lfm::block_texel_source(ii, jj, S).count > 1;
              for (int c = 0; c < 3; ++c)
                if (clipped(term.surface, bx + ii, by + jj, c)) {
                  own += is_own;
                  extrapolated += is_extrapolated;
                }
            }
        }
      }
      const int N = b.view_resolution;
      for (const auto& [tx, ty] : b.view_tiles)
        for (int cell = 0; cell < N * N; ++cell) {
          if (!lfm::view_cell_used(cell, N)) continue;
          for (int c = 0; c < 3; ++c) own += clipped(term.view, tx + 1 + cell % N, ty + 1 + cell / N, c);
        }
    }
    CHECK(b.clamped_values == own);
    CHECK(b.clamped_extrapolated == extrapolated);
    if (gain == 0.3) CHECK(own + extrapolated == 0);
    if (gain == 3.0) {  // scale 4 covers every factor value, yet some hypotenuse texels leave [-1, 1]
      CHECK(own == 0);
      CHECK(extrapolated > 0);
    }
    if (gain == 12.0) {
      CHECK(own > 0);
      CHECK(extrapolated > 0);
    }
  }
}

namespace {

// The pass plan tiling.h documents, from which parts are present.
std::vector<lfm::BundlePass> documented_plan(const lfm::Bundle& b) {
  using lfm::Sign;
  std::vector<lfm::BundlePass> plan = {
      {lfm::BundlePass::Kind::depth, 0, 0, Sign::pos, Sign::pos, lfm::raster::Blend::none}};
  auto add = [&](int k, int j, Sign s, Sign v, lfm::raster::Blend blend) {
    if (b.terms[k].surface[static_cast<int>(s)].present() && b.terms[k].view[static_cast<int>(v)].present())
      plan.push_back({lfm::BundlePass::Kind::term, k, j, s, v, blend});
  };
  for (int k = 0; k < b.rank; ++k)
    for (int j = 0; j < b.slots; ++j) {
      add(k, j, Sign::pos, Sign::pos, lfm::raster::Blend::add);
      add(k, j, Sign::neg, Sign::neg, lfm::raster::Blend::add);
    }
  for (int k = 0; k < b.rank; ++k)
    for (int j = 0; j < b.slots; ++j) {
      add(k, j, Sign::pos, Sign::neg, lfm::raster::Blend::reverse_subtract);
      add(k, j, Sign::neg, Sign::pos, lfm::raster::Blend::reverse_subtract);
    }
  return plan;
}

void check_plan(const lfm::Bundle& b) {
  const std::vector<lfm::BundlePass> want = documented_plan(b);
  REQUIRE(b.passes.size() == want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    INFO("pass " << i);
    CHECK(b.passes[i].kind == want[i].kind);
    CHECK(b.passes[i].blend == want[i].blend);
    if (want[i].kind == lfm::BundlePass::Kind::depth) continue;
    CHECK(b.passes[i].term == want[i].term);
    CHECK(b.passes[i].slot == want[i].slot);
    CHECK(b.passes[i].surface_sign == want[i].surface_sign);
    CHECK(b.passes[i].view_sign == want[i].view_sign);
  }
  // The same rules read as properties: depth first and only first; adds (equal signs) before
  // subtracts (opposite signs); inside each group (term, slot) ascending.
  REQUIRE(!b.passes.empty());
  CHECK(b.passes[0].kind == lfm::BundlePass::Kind::depth);
  bool subtracting = false;
  std::array<int, 2> last{-1, -1};
  for (std::size_t i = 1; i < b.passes.size(); ++i) {
    const lfm::BundlePass& p = b.passes[i];
    CHECK(p.kind == lfm::BundlePass::Kind::term);
    const bool sub = p.blend == lfm::raster::Blend::reverse_subtract;
    CHECK((sub || p.blend == lfm::raster::Blend::add));
    CHECK(sub == (p.surface_sign != p.view_sign));
    if (sub && !subtracting) {
      subtracting = true;
      last = {-1, -1};
    }
    CHECK(sub == subtracting);  // no add after the first subtract
    const bool ascending = std::array<int, 2>{p.term, p.slot} >= last;
    CHECK(ascending);
    last = {p.term, p.slot};
  }
}

}  // namespace

TEST_CASE("TileToImage: parts present exactly where values of that sign are, and the pass plan order") {
  const lfm::ResampledLightField lf = grid_field(lfm::Partition::vertex_centred, 1.0, 13);
  const lfm::LightFieldFactors f = factor_field(lf, lfm::factor::Method::svd, 3);
  const lfm::Bundle b = lfm::TileToImage(lf, lfm::GenVerInfo(lf.mesh), f);
  REQUIRE(b.terms.size() == 3);
  int subtracts = 0;
  for (int k = 0; k < 3; ++k) {
    const lfm::BundleTerm& term = b.terms[k];
    // Absent parts carry no file name and no texels; present ones are named by term and sign.
    for (int s = 0; s < 2; ++s) {
      const std::string sign = s == 0 ? "pos" : "neg";
      for (const auto& [a, kind] : {std::pair{&term.surface[s], "surface"}, std::pair{&term.view[s], "view"}}) {
        INFO("term " << k << " " << kind << " " << sign);
        if (a->present()) {
          CHECK(a->file == std::string(kind) + "_" + std::to_string(k) + "_" + sign + ".png");
          CHECK(std::any_of(a->values.begin(), a->values.end(), [](float v) { return v != 0; }));
        } else {
          CHECK(a->file.empty());
          CHECK(a->rgb.empty());
        }
      }
    }
  }
  // A part is present iff some texel needs it (factor values of that sign: the float values
  // of tiling.h's rule, computed here from the factors).
  const std::vector<OwnerScales> sc = owner_scales(f, b);
  for (int k = 0; k < 3; ++k) {
    bool surface_sign[2] = {false, false}, view_sign[2] = {false, false};
    for (int o = 0; o < static_cast<int>(f.owners.size()); ++o)
      for (int c = 0; c < 3; ++c) {
        const auto& of = f.owners[o];
        if (sc[o].alpha[k * 3 + c] == 0) continue;
        for (Eigen::Index r = 0; r < of.view[c].rows(); ++r) {
          view_sign[0] |= of.view[c](r, k) > 0;
          view_sign[1] |= of.view[c](r, k) < 0;
        }
      }
    for (int t = 0; t < static_cast<int>(lf.mesh.triangles.size()); ++t)
      for (int j = 0; j < 3; ++j) {
        const int o = slot_owner(lf, t, j), S = b.triangle_size[t];
        const auto rows = row_map(lf, o);
        for (int c = 0; c < 3; ++c)
          for (int jj = -1; jj <= S; ++jj)
            for (int ii = -1; ii <= S; ++ii) {
              const lfm::BlockTexelSource src = lfm::block_texel_source(ii, jj, S);
              double v = 0;
              for (int q = 0; q < src.count; ++q)
                v += src.weight[q] * sc[o].alpha[k * 3 + c] * f.owners[o].surface[c](rows.at({t, src.texel[q]}), k);
              surface_sign[0] |= v > 0;
              surface_sign[1] |= v < 0;
            }
      }
    INFO("term " << k);
    CHECK(b.terms[k].surface[0].present() == surface_sign[0]);
    CHECK(b.terms[k].surface[1].present() == surface_sign[1]);
    CHECK(b.terms[k].view[0].present() == view_sign[0]);
    CHECK(b.terms[k].view[1].present() == view_sign[1]);
  }
  check_plan(b);
  for (const lfm::BundlePass& p : b.passes) subtracts += p.blend == lfm::raster::Blend::reverse_subtract;
  // SVD terms past the first change sign: the plan has subtractive passes.
  CHECK(subtracts > 0);
  CHECK(b.terms[1].view[1].present());
}

TEST_CASE("TileToImage, method nmf: no negative parts, no subtractive passes") {
  const lfm::ResampledLightField lf = grid_field(lfm::Partition::vertex_centred, 1.0, 17);
  const lfm::LightFieldFactors f = factor_field(lf, lfm::factor::Method::nmf, 2);
  const lfm::Bundle b = lfm::TileToImage(lf, lfm::GenVerInfo(lf.mesh), f);
  CHECK(b.method == "nmf");
  for (int k = 0; k < 2; ++k) {
    INFO("term " << k);
    CHECK(b.terms[k].surface[0].present());
    CHECK(b.terms[k].view[0].present());
    CHECK_FALSE(b.terms[k].surface[1].present());
    CHECK_FALSE(b.terms[k].view[1].present());
  }
  check_plan(b);
  for (const lfm::BundlePass& p : b.passes) CHECK(p.blend != lfm::raster::Blend::reverse_subtract);
  CHECK(b.passes.size() == 1 + 2 * 3);  // depth + (pos x pos) per term and slot
  // The factors are non-negative, but the hypotenuse extrapolation of a non-negative factor
  // need not be (slot 0's hat is 0 on the hypotenuse and negative past it): NMF bundles keep
  // it clamped at 0, so that they stay additive. Every other texel is alpha times its factor.
  const std::vector<OwnerScales> sc = owner_scales(f, b);
  int clamped_at_zero = 0;
  for (int t = 0; t < static_cast<int>(lf.mesh.triangles.size()); ++t)
    for (int j = 0; j < 3; ++j) {
      const int o = slot_owner(lf, t, j), S = b.triangle_size[t];
      const auto rows = row_map(lf, o);
      const auto [bx, by] = b.surface_blocks[t][j];
      for (int k = 0; k < 2; ++k)
        for (int c = 0; c < 3; ++c)
          for (int jj = -1; jj <= S; ++jj)
            for (int ii = -1; ii <= S; ++ii) {
              const lfm::BlockTexelSource src = lfm::block_texel_source(ii, jj, S);
              double v = 0;
              for (int q = 0; q < src.count; ++q) {
                const double g = f.owners[o].surface[c](rows.at({t, src.texel[q]}), k);
                CHECK(g >= 0);
                v += src.weight[q] * sc[o].alpha[k * 3 + c] * g;
              }
              clamped_at_zero += v < 0;
              CHECK(std::abs(signed_value(b.terms[k].surface, bx + ii, by + jj, c) - std::max(v, 0.0)) <= kFloatValueTol);
            }
    }
  CHECK(clamped_at_zero > 0);  // the case the clamp is for does occur
}

TEST_CASE("TileToImage: atlas layout - blocks inside, disjoint, shelf order, view tiles row by row") {
  for (lfm::Partition p : {lfm::Partition::vertex_centred, lfm::Partition::triangle_centred}) {
    const lfm::ResampledLightField lf = grid_field(p, 1.0, 21, false, 4, 3);
    const lfm::LightFieldFactors f = factor_field(lf, lfm::factor::Method::svd, 2);
    const lfm::Bundle b = lfm::TileToImage(lf, lfm::GenVerInfo(lf.mesh), f);
    const bool vc = p == lfm::Partition::vertex_centred;
    INFO(b.partition);
    const int nt = static_cast<int>(lf.mesh.triangles.size());
    const int W = b.surface_atlas_width, H = b.surface_atlas_height;
    // Every term's atlases have the atlas size (one layout for all terms).
    for (const lfm::BundleTerm& term : b.terms)
      for (int s = 0; s < 2; ++s) {
        if (term.surface[s].present()) {
          CHECK(term.surface[s].width == W);
          CHECK(term.surface[s].height == H);
          CHECK(term.surface[s].rgb.size() == static_cast<std::size_t>(W) * H * 3);
        }
        if (term.view[s].present()) {
          CHECK(term.view[s].width == b.view_atlas_width);
          CHECK(term.view[s].height == b.view_atlas_height);
        }
      }
    // Blocks: inside the atlas, no texel in two blocks.
    std::vector<int> owner_of(static_cast<std::size_t>(W) * H, -1);
    double area = 0;
    int widest = 0;
    struct Placed {
      int S, t, j, x, y;
    };
    std::vector<Placed> placed;
    for (int t = 0; t < nt; ++t) {
      const int S = b.triangle_size[t];
      CHECK(S == lf.textures[t].size);
      for (int j = 0; j < b.slots; ++j) {
        const int x0 = b.surface_blocks[t][j][0] - 1, y0 = b.surface_blocks[t][j][1] - 1;
        placed.push_back({S, t, j, x0, y0});
        area += (S + 2.0) * (S + 2.0);
        widest = std::max(widest, S + 2);
        INFO("triangle " << t << " slot " << j);
        REQUIRE(x0 >= 0);
        REQUIRE(y0 >= 0);
        REQUIRE(x0 + S + 2 <= W);
        REQUIRE(y0 + S + 2 <= H);
        for (int y = y0; y < y0 + S + 2; ++y)
          for (int x = x0; x < x0 + S + 2; ++x) {
            CHECK(owner_of[static_cast<std::size_t>(y) * W + x] == -1);
            owner_of[static_cast<std::size_t>(y) * W + x] = t * 3 + j;
          }
      }
    }
    // Width: the smallest multiple of 4 at least sqrt(area) and the widest block.
    const int want_w = (std::max(widest, static_cast<int>(std::ceil(std::sqrt(area)))) + 3) / 4 * 4;
    CHECK(W == want_w);
    // Shelves: in packing order (S descending, then triangle, then slot) each block is right
    // of the previous one on its shelf, or starts a lower shelf at x = 0.
    std::stable_sort(placed.begin(), placed.end(), [](const Placed& a, const Placed& q) {
      return a.S != q.S ? a.S > q.S : a.t != q.t ? a.t < q.t : a.j < q.j;
    });
    for (std::size_t k = 1; k < placed.size(); ++k) {
      const Placed &a = placed[k - 1], &q = placed[k];
      const bool same_shelf = q.y == a.y && q.x == a.x + a.S + 2;
      const bool new_shelf = q.x == 0 && q.y > a.y;
      CHECK((same_shelf || new_shelf));
    }
    // View tiles: owner o at ((o % cols) T, (o / cols) T), cols = ceil(sqrt(owners)).
    const int owners = vc ? static_cast<int>(lf.mesh.vertices.size()) : nt;
    const int T = b.view_resolution + 2, cols = static_cast<int>(std::ceil(std::sqrt(owners)));
    REQUIRE(b.view_tiles.size() == static_cast<std::size_t>(owners));
    CHECK(b.view_atlas_width == cols * T);
    CHECK(b.view_atlas_height == (owners + cols - 1) / cols * T);
    for (int o = 0; o < owners; ++o) {
      CHECK(b.view_tiles[o][0] == (o % cols) * T);
      CHECK(b.view_tiles[o][1] == (o / cols) * T);
      CHECK(b.view_tiles[o][0] + T <= b.view_atlas_width);
      CHECK(b.view_tiles[o][1] + T <= b.view_atlas_height);
    }
    // Partition: 3 slots (corner vertices) or 1 (the triangle itself) and a frame per owner.
    CHECK(b.slots == (vc ? 3 : 1));
    CHECK(b.partition == (vc ? "vertex-centred" : "triangle-centred"));
    REQUIRE(b.frames.size() == static_cast<std::size_t>(owners));
    check_plan(b);
    for (const lfm::BundlePass& pass : b.passes) CHECK(pass.slot < b.slots);
    if (!vc) {
      // Triangle-centred frames: z is the face normal (+z for this grid), x y z orthonormal.
      for (const lfm::OwnerFrame& fr : b.frames) {
        CHECK(fr.z.z() == doctest::Approx(1.0));
        CHECK(std::abs(fr.x.dot(fr.z)) < 1e-12);
        CHECK(fr.y.isApprox(fr.z.cross(fr.x)));
      }
    }
  }
}

TEST_CASE("TileToImage: factors of another light field are refused") {
  const lfm::ResampledLightField vc = grid_field(lfm::Partition::vertex_centred, 1.0, 3);
  const lfm::ResampledLightField tc = grid_field(lfm::Partition::triangle_centred, 1.0, 3);
  const lfm::LightFieldFactors f = factor_field(vc, lfm::factor::Method::svd, 1);
  CHECK_THROWS_AS(lfm::TileToImage(tc, lfm::GenVerInfo(tc.mesh), f), std::invalid_argument);
  lfm::LightFieldFactors fewer = f;
  fewer.owners.pop_back();
  CHECK_THROWS_AS(lfm::TileToImage(vc, lfm::GenVerInfo(vc.mesh), fewer), std::invalid_argument);
}

TEST_CASE("TileToImage: surface_factors_done runs once between the surface and the view atlases, and freeing the surface factors there changes no texel") {
  const lfm::ResampledLightField lf = grid_field(lfm::Partition::vertex_centred, 1.0, 13);
  const lfm::LightFieldFactors f = factor_field(lf, lfm::factor::Method::svd, 3);
  const lfm::VertexFrames frames = lfm::GenVerInfo(lf.mesh);
  lfm::TilingOptions plain;
  plain.threads = 2;
  const lfm::Bundle a = lfm::TileToImage(lf, frames, f, plain);
  // What lfm process does (ref/pipeline/pipeline.cpp): the surface columns freed in the hook.
  lfm::LightFieldFactors g = f;
  int calls = 0;
  lfm::TilingOptions freeing = plain;
  freeing.surface_factors_done = [&] {
    ++calls;
    for (lfm::OwnerFactors& of : g.owners)
      for (Eigen::MatrixXf& s : of.surface) Eigen::MatrixXf().swap(s);
  };
  const lfm::Bundle b = lfm::TileToImage(lf, frames, g, freeing);
  CHECK(calls == 1);
  for (const lfm::OwnerFactors& of : g.owners) CHECK(of.surface[0].size() == 0);
  REQUIRE(a.terms.size() == b.terms.size());
  for (std::size_t k = 0; k < a.terms.size(); ++k)
    for (int s = 0; s < 2; ++s)
      for (const auto& [x, y] : {std::pair{&a.terms[k].surface[s], &b.terms[k].surface[s]},
                                 std::pair{&a.terms[k].view[s], &b.terms[k].view[s]}}) {
        INFO("term " << k << " sign " << s << " " << x->file);
        CHECK(x->file == y->file);
        CHECK(x->width == y->width);
        CHECK(x->height == y->height);
        CHECK(x->rgb == y->rgb);
        CHECK(x->values == y->values);
      }
  CHECK(a.clamped_values == b.clamped_values);
  CHECK(a.clamped_extrapolated == b.clamped_extrapolated);
  CHECK(a.passes.size() == b.passes.size());
  // A hook that zeroes the view factors: the surface atlases are the plain run's (every one
  // filled before it), and every view atlas is zero, so dropped (none filled before it).
  lfm::LightFieldFactors h = f;
  lfm::TilingOptions zeroing = plain;
  zeroing.surface_factors_done = [&] {
    for (lfm::OwnerFactors& of : h.owners)
      for (Eigen::MatrixXf& v : of.view) v.setZero();
  };
  const lfm::Bundle z = lfm::TileToImage(lf, frames, h, zeroing);
  for (std::size_t k = 0; k < z.terms.size(); ++k) {
    CHECK(z.terms[k].surface[0].rgb == a.terms[k].surface[0].rgb);
    CHECK_FALSE(z.terms[k].view[0].present());  // every view value zero: the part is dropped
  }
}
