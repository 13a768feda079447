// View-map resolution per owner (`--view-res auto`, view_resampling.h): the rule that picks N
// from the views' spacing, the one-cell map of a barely visible vertex, and everything that
// follows N per owner: the version-2 bundle (tiles of several sizes), the draw list, the float
// renderers and the resampled light field rendered directly.
#include "ref/bundle/bundle.h"
#include "ref/bundle/tiling.h"
#include "ref/render/render.h"
#include "ref/resampling/resample_io.h"
#include "ref/resampling/view_resampling.h"
#include "ref/scene/calibration.h"
#include "ref/scene/frames.h"
#include "synthetic_light_field.h"
#include "temp_dir.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

namespace {

namespace fs = std::filesystem;

// An m x m lattice of points spaced h, centred on (cx, cy).
std::vector<Eigen::Vector2d> lattice(int m, double h, double cx = 0, double cy = 0) {
  std::vector<Eigen::Vector2d> p;
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < m; ++i) p.push_back({cx + (i - (m - 1) / 2.0) * h, cy + (j - (m - 1) / 2.0) * h});
  return p;
}

// grid_field with owner o's view map rebuilt at resolution res[o % res.size()] (the light field
// of `--view-res auto`, with the resolutions chosen by the test instead of the rule).
lfm::ResampledLightField mixed_field(const std::vector<int>& res, bool blind_vertex) {
  lfm::ResampledLightField lf = lfm::test::grid_field(lfm::Partition::vertex_centred, 0.9, 5, blind_vertex);
  lf.view_resolution = lfm::kViewResolutionAuto;
  for (std::size_t o = 0; o < lf.view_maps.size(); ++o) {
    const lfm::ViewMap m = lf.view_maps[o];
    lf.view_maps[o] = lfm::build_view_map(m.views, m.points, res[o % res.size()]);
  }
  return lf;
}

lfm::CameraView grid_camera() {
  return lfm::look_at_camera({1.4, 0.9, 3.5}, {1.5, 1.0, 0.0}, {0, 1, 0}, 50, 96, 80);
}

double max_abs_diff(const lfm::Image& a, const lfm::Image& b) {
  REQUIRE(a.pixels.size() == b.pixels.size());
  double d = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) d = std::max(d, std::abs(double(a.pixels[i]) - b.pixels[i]));
  return d;
}

}  // namespace

TEST_CASE("view_spacing and choose_view_resolution: the median nearest-neighbour distance, two cells per spacing") {
  // A lattice spaced h: every point's nearest neighbour is at h.
  CHECK(lfm::view_spacing(lattice(5, 0.1)) == doctest::Approx(0.1).epsilon(1e-12));
  CHECK(lfm::view_spacing(lattice(3, 0.4, 0.1, -0.2)) == doctest::Approx(0.4).epsilon(1e-12));
  // N is the smallest of 8, 16, 32 with 2 / N <= d / 2: d >= 0.5 -> 8, d >= 0.25 -> 16, else 32.
  auto n_for = [](double d) {  // two points at distance d
    return lfm::choose_view_resolution({{-d / 2, 0.1}, {d / 2, 0.1}});
  };
  CHECK(lfm::view_spacing({{-0.3, 0.1}, {0.3, 0.1}}) == doctest::Approx(0.6));
  CHECK(n_for(0.9) == 8);
  CHECK(n_for(0.5) == 8);  // 2/8 = 0.25 = 0.5/2: equality meets
  CHECK(n_for(0.49) == 16);
  CHECK(n_for(0.25) == 16);
  CHECK(n_for(0.24) == 32);
  CHECK(n_for(0.01) == 32);  // finer than 32 is not offered: the largest
  // Three nearly collinear points far apart: spaced along their line, not by their thin hull.
  CHECK(lfm::choose_view_resolution({{-0.8, 0.0}, {0.0, 0.001}, {0.8, 0.0}}) == 8);
  // The median, not the mean: one close pair among points spaced 0.6 does not refine the map
  // (nearest distances 0.02, 0.02, 0.6, 0.6, 0.6: median 0.6).
  CHECK(lfm::view_spacing({{0.0, 0.0}, {0.02, 0.0}, {0.0, 0.6}, {0.62, 0.0}, {-0.6, 0.0}}) == doctest::Approx(0.6));
  // An even count: the mean of the two middle values (0.2 and 0.4 of 0.2, 0.2, 0.4, 0.4).
  CHECK(lfm::view_spacing({{0.0, 0.0}, {0.2, 0.0}, {0.0, 0.6}, {0.0, 1.0}}) == doctest::Approx(0.3));
  // The order of the points and exact duplicates do not matter.
  std::vector<Eigen::Vector2d> p = lattice(4, 0.15, 0.05, 0.1);
  p[5].x() += 0.01;
  const double d0 = lfm::view_spacing(p);
  std::mt19937_64 g(3);
  std::shuffle(p.begin(), p.end(), g);
  p.push_back(p[2]);
  CHECK(lfm::view_spacing(p) == d0);
  // No view and one view (also repeated): spacing 0, the one-cell map.
  CHECK(lfm::view_spacing({}) == 0);
  CHECK(lfm::choose_view_resolution({}) == lfm::kSingleViewResolution);
  CHECK(lfm::choose_view_resolution({{0.2, 0.3}, {0.2, 0.3}}) == lfm::kSingleViewResolution);
  // What `--view-res` accepts.
  CHECK(lfm::view_resolution_from_string("auto") == lfm::kViewResolutionAuto);
  CHECK(lfm::view_resolution_from_string("16") == 16);
  CHECK_THROWS_WITH(lfm::view_resolution_from_string("12"), doctest::Contains("8, 16, 32 or auto"));
  CHECK_THROWS_AS(lfm::check_view_resolution(1), std::invalid_argument);  // not a global N
  CHECK_NOTHROW(lfm::check_map_resolution(1));
}

TEST_CASE("build_view_map with auto: the rule's N, and one view makes a map of one cell") {
  const lfm::ViewMap dense = lfm::build_view_map({0, 1, 2, 3, 4, 5, 6, 7, 8}, lattice(3, 0.2), lfm::kViewResolutionAuto);
  CHECK(dense.resolution == 32);  // d = 0.2 < 0.25
  CHECK(dense.cells == lfm::used_view_cells(32));
  const lfm::ViewMap sparse = lfm::build_view_map({0, 1, 2, 3}, lattice(2, 1.2), lfm::kViewResolutionAuto);
  CHECK(sparse.resolution == 8);  // d = 1.2
  const lfm::ViewMap one = lfm::build_view_map({4}, {{0.3, -0.2}}, lfm::kViewResolutionAuto);
  CHECK(one.resolution == lfm::kSingleViewResolution);
  CHECK(one.fallback == lfm::ViewMapFallback::single_view);
  REQUIRE(one.cells == std::vector<int>{0});  // the centre (0, 0) of the 1 x 1 grid is in the disk
  CHECK(one.blends[0].weight[0] == 1.0);
  const lfm::ViewMap none = lfm::build_view_map({}, {}, lfm::kViewResolutionAuto);
  CHECK(none.cells.empty());
  CHECK(none.resolution == lfm::kSingleViewResolution);
  // The tile of a one-cell map: every texel of the 3 x 3 tile is that cell.
  CHECK(lfm::view_tile_sources(1) == std::vector<int>(9, 0));
}

TEST_CASE("TileToImage with a resolution per owner: version 2, tiles of their own sizes, disjoint, inside") {
  const lfm::ResampledLightField lf = mixed_field({8, 16, 32, 1}, true);
  const lfm::VertexFrames frames = lfm::GenVerInfo(lf.mesh);
  const lfm::Bundle b = lfm::TileToImage(lf, frames, lfm::test::factor_field(lf, lfm::factor::Method::svd, 2));
  REQUIRE(b.adaptive());
  CHECK(b.rank_target.empty());
  CHECK(b.view_resolution == 32);
  const int owners = static_cast<int>(b.frames.size());
  std::vector<std::array<int, 4>> rects;
  for (int o = 0; o < owners; ++o) {
    CHECK(b.owner_view_resolution(o) == lf.view_maps[o].resolution);
    // Vertex 0 sees nothing: rank 0, no tile; a one-cell map has rank 1 (a matrix of one
    // column); every other owner keeps K = 2.
    CHECK(b.owner_rank(o) == (o == 0 ? 0 : b.owner_view_resolution(o) == 1 ? 1 : 2));
    if (o == 0) {
      CHECK(b.view_tiles[o] == std::array<int, 2>{-1, -1});
      continue;
    }
    const int side = b.owner_view_resolution(o) + 2;
    const auto [x, y] = b.view_tiles[o];
    CHECK(x >= 0);
    CHECK(y >= 0);
    CHECK(x + side <= b.view_atlas_width);
    CHECK(y + side <= b.terms[1].view_size[1]);
    rects.push_back({x, y, side, o});
  }
  for (std::size_t a = 0; a < rects.size(); ++a)
    for (std::size_t c = a + 1; c < rects.size(); ++c) {
      const auto& p = rects[a];
      const auto& q = rects[c];
      const bool apart = p[0] + p[2] <= q[0] || q[0] + q[2] <= p[0] || p[1] + p[2] <= q[1] || q[1] + q[2] <= p[1];
      CHECK_MESSAGE(apart, "tiles of owners ", p[3], " and ", q[3], " overlap");
    }
  // No pass draws a slot of the blind vertex.
  for (const lfm::BundlePass& p : b.passes)
    if (p.kind == lfm::BundlePass::Kind::term)
      for (std::uint32_t t : lfm::pass_triangles(b, p.term, p.slot)) CHECK(b.slot_owner(static_cast<int>(t), p.slot) != 0);
}

TEST_CASE("a bundle with a resolution per owner renders its light field: factors of full rank equal the ceiling") {
  // Every cell blends the same six views, so each owner's matrix has rank <= 6: K = 6 reproduces
  // it, and render_float of the bundle equals render_light_field of the light field, each owner
  // read at its own N in both (texture coordinates in render.cpp, cell blends in the other).
  const lfm::ResampledLightField lf = mixed_field({16, 8, 32, 1, 8}, false);
  const lfm::VertexFrames frames = lfm::GenVerInfo(lf.mesh);
  const lfm::Bundle b = lfm::TileToImage(lf, frames, lfm::test::factor_field(lf, lfm::factor::Method::svd, 6));
  const lfm::CameraView cam = grid_camera();
  const lfm::Image f = lfm::render_float(b, cam, 2), l = lfm::render_light_field(b, lf, cam, 2);
  double sum = 0;
  for (float v : l.pixels) sum += v;
  CHECK(sum > 1);  // the grid is in view
  CHECK(max_abs_diff(f, l) < 2e-4);
  // A resolution the bundle does not have is a different light field.
  lfm::ResampledLightField other = lf;
  other.view_maps[1] = lfm::build_view_map(lf.view_maps[1].views, lf.view_maps[1].points, 32);
  CHECK_THROWS_WITH(lfm::render_light_field(b, other, cam, 2), doctest::Contains("owner 1"));
  // The exact rasterizer agrees with the float render within the 8-bit budget.
  const lfm::ImageU8 e = lfm::render_frame(b, cam, lfm::raster::profile_exact(), lfm::RenderFault::none, 2);
  int worst = 0;
  for (std::size_t i = 0; i < e.pixels.size(); ++i)
    worst = std::max(worst, static_cast<int>(std::lround(std::abs(e.pixels[i] - 255.0 * std::clamp(f.pixels[i], 0.0f, 1.0f)))));
  CHECK(worst <= 8);
}

TEST_CASE("auto that gives every owner one N and K terms makes the version-1 bundle of that N, bit for bit") {
  lfm::ResampledLightField lf = lfm::test::grid_field(lfm::Partition::vertex_centred, 1.0, 7, false);
  const lfm::VertexFrames frames = lfm::GenVerInfo(lf.mesh);
  const lfm::LightFieldFactors f = lfm::test::factor_field(lf, lfm::factor::Method::svd, 2);
  const lfm::Bundle fixed = lfm::TileToImage(lf, frames, f);
  lf.view_resolution = lfm::kViewResolutionAuto;  // every map keeps its N = 8
  const lfm::Bundle same = lfm::TileToImage(lf, frames, f);
  CHECK_FALSE(same.adaptive());
  CHECK(same.view_resolution == 8);
  CHECK(same.view_tiles == fixed.view_tiles);
  const TempDir dir("view_resolution_v1");
  lfm::write_bundle(fixed, dir.path / "fixed", false);
  lfm::write_bundle(same, dir.path / "auto", false);
  for (const auto& e : fs::directory_iterator(dir.path / "fixed"))
    CHECK(slurp(e.path()) == slurp(dir.path / "auto" / e.path().filename()));
  // One owner with another N makes it version 2, and every owner is drawn at its own N.
  lf.view_maps[5] = lfm::build_view_map(lf.view_maps[5].views, lf.view_maps[5].points, 16);
  const lfm::Bundle mixed = lfm::TileToImage(lf, frames, lfm::test::factor_field(lf, lfm::factor::Method::svd, 2));
  REQUIRE(mixed.adaptive());
  CHECK(mixed.owner_view_resolution(5) == 16);
  CHECK(mixed.owner_view_resolution(4) == 8);
}

TEST_CASE("version 2 with resolutions per owner: written, read back, damaged resolutions refused") {
  const lfm::ResampledLightField lf = mixed_field({32, 8, 1, 16}, true);
  const lfm::VertexFrames frames = lfm::GenVerInfo(lf.mesh);
  lfm::Bundle b = lfm::TileToImage(lf, frames, lfm::test::factor_field(lf, lfm::factor::Method::svd, 2));
  b.name = "grid";
  const TempDir dir("view_resolution_bundle");
  const fs::path out = dir.path / "bundle";
  lfm::write_bundle(b, out, false, 2);
  const lfm::Bundle r = lfm::read_bundle(out);
  CHECK(r.owner_view_resolutions == b.owner_view_resolutions);
  CHECK(r.view_tiles == b.view_tiles);
  const lfm::CameraView cam = grid_camera();
  CHECK(lfm::render_frame(r, cam, lfm::raster::profile_exact()).pixels ==
        lfm::render_frame(b, cam, lfm::raster::profile_exact()).pixels);
  const nlohmann::json m = nlohmann::json::parse(slurp(out / "manifest.json"));
  CHECK(m["version"] == 2);
  CHECK_FALSE(m["view_maps"].contains("tile"));
  auto refused = [&](nlohmann::json changed, const std::string& what) {
    spit(out / "manifest.json", changed.dump());
    CHECK_THROWS_WITH(lfm::read_bundle(out), doctest::Contains(what.c_str()));
  };
  {
    nlohmann::json c = m;
    c["view_maps"]["resolutions"][1] = 12;
    refused(c, "view_maps.resolutions[1]");
  }
  {
    nlohmann::json c = m;
    c["view_maps"]["resolutions"].erase(c["view_maps"]["resolutions"].begin());
    refused(c, "view_maps.resolutions");
  }
  {
    nlohmann::json c = m;  // a larger tile no longer fits where owner 2's 3 x 3 tile was
    for (auto& n : c["view_maps"]["resolutions"]) n = 32;
    refused(c, "view_maps.tiles");
  }
}

TEST_CASE("resampled.lfr keeps each map's resolution and the header says auto") {
  lfm::ResampledLightField lf = lfm::test::grid_field(lfm::Partition::vertex_centred, 1.0, 9, true);
  lf.view_resolution = lfm::kViewResolutionAuto;
  for (lfm::ViewMap& m : lf.view_maps) m = lfm::build_view_map(m.views, m.points, lfm::kViewResolutionAuto);
  std::set<int> seen;
  for (const lfm::ViewMap& m : lf.view_maps) seen.insert(m.resolution);
  CHECK(seen.count(lfm::kSingleViewResolution) == 1);  // the blind vertex
  const TempDir dir("view_resolution_lfr");
  lfm::write_resampled(lf, dir.path / "resampled.lfr");
  const lfm::ResampledLightField r = lfm::read_resampled(dir.path / "resampled.lfr");
  CHECK(r.view_resolution == lfm::kViewResolutionAuto);
  REQUIRE(r.view_maps.size() == lf.view_maps.size());
  for (std::size_t o = 0; o < lf.view_maps.size(); ++o) {
    CHECK(r.view_maps[o].resolution == lf.view_maps[o].resolution);
    CHECK(r.view_maps[o].cells == lf.view_maps[o].cells);
  }
}
