// Surface no view saw (ref/resampling/unseen_surface.h): a vertex map keeps the views of its
// seen ring triangles, and an unseen triangle's rows hold its corners' colours.
#include "ref/resampling/decomposition.h"
#include "ref/resampling/unseen_surface.h"

#include <doctest/doctest.h>

#include <cmath>

namespace {

// A unit square of two triangles: triangle 0 (0, 1, 2) seen by views 0, 1, 2, triangle 1
// (1, 3, 2) by none. Size class 3 (6 texels); sample values differ per view, texel, channel.
lfm::ResampledLightField square() {
  lfm::ResampledLightField lf;
  lf.partition = lfm::Partition::vertex_centred;
  lf.views = 3;
  lf.view_resolution = 8;
  lf.sizes = {3};
  lf.mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  lf.mesh.triangles = {{0, 1, 2}, {1, 3, 2}};
  lf.rings = lfm::vertex_rings(lf.mesh);
  lf.textures.resize(2);
  for (auto& tex : lf.textures) tex.size = 3;
  lf.textures[0].views = {0, 1, 2};
  lf.textures[0].largest_view = 0;
  for (int s = 0; s < 3; ++s)
    for (int k = 0; k < lf.textures[0].texels(); ++k)
      for (int ch = 0; ch < 3; ++ch) lf.textures[0].samples.push_back(0.1f * (s + 1) + 0.01f * k + 0.001f * ch);
  lf.value_min = 0;
  lf.value_max = 1;
  const std::vector<Eigen::Vector2d> points = {{0.3, 0.1}, {-0.4, 0.2}, {0.1, -0.5}};
  for (int v = 0; v < 4; ++v) {
    const std::vector<int> views = lfm::vertex_map_views(lf, v);
    std::vector<Eigen::Vector2d> p;
    for (int u : views) p.push_back(points[u]);
    lf.view_maps.push_back(lfm::build_view_map(views, p, 8));
  }
  return lf;
}

}  // namespace

TEST_CASE("a vertex map takes the views common to its ring's seen triangles") {
  const lfm::ResampledLightField lf = square();
  CHECK(lfm::vertex_map_views(lf, 0) == std::vector<int>{0, 1, 2});
  CHECK(lfm::vertex_map_views(lf, 1) == std::vector<int>{0, 1, 2});  // ring {0, 1}: 1 unseen
  CHECK(lfm::vertex_map_views(lf, 3).empty());                        // ring {1}: all unseen
}

TEST_CASE("an unseen triangle's rows hold its corner's colour, hat-weighted, in both forms") {
  const lfm::ResampledLightField lf = square();
  // Vertex 1 is corner 1 of triangle 0 (texel (S - 1, 0)) and corner 0 of triangle 1.
  const std::vector<float> fill = lfm::unseen_texture(lf, 1, 1);
  const int nk = lf.textures[1].texels();
  REQUIRE(fill.size() == 3u * nk * 3);
  const int corner_texel = lfm::texel_index(2, 0, 3);
  for (int s = 0; s < 3; ++s)
    for (int k = 0; k < nk; ++k)
      for (int ch = 0; ch < 3; ++ch)
        CHECK(fill[(s * nk + k) * 3 + ch] == lf.textures[0].texture(s)[corner_texel * 3 + ch]);
  CHECK_THROWS_AS(lfm::unseen_texture(lf, 1, 0), std::logic_error);  // triangle 0 is seen

  const lfm::LightFieldMatrix m = lfm::light_field_matrix(lf, 1);
  const lfm::LightFieldProduct p = lfm::light_field_product(lf, 1);
  const lfm::ViewMap& map = lf.view_maps[1];
  REQUIRE(m.column_count() == static_cast<Eigen::Index>(map.cells.size()));
  REQUIRE(m.column_count() > 0);
  for (Eigen::Index r = 0; r < m.row_count(); ++r) {
    if (m.rows[r].triangle != 1) continue;
    for (Eigen::Index c = 0; c < m.column_count(); ++c)
      for (int ch = 0; ch < 3; ++ch) {
        double blend = 0;
        for (int q = 0; q < map.blends[c].size(); ++q)
          blend += map.blends[c].weight[q] * fill[(map.blends[c].slot[q] * nk + m.rows[r].texel) * 3 + ch];
        CHECK(m.channel[ch](r, c) == doctest::Approx(m.rows[r].hat * blend).epsilon(1e-6));
      }
  }
  for (int ch = 0; ch < 3; ++ch) {
    const Eigen::MatrixXd product = p.samples[ch] * p.blend;
    CHECK((product - m.channel[ch].cast<double>()).cwiseAbs().maxCoeff() < 1e-6);
  }
  // Vertex 3 sees nothing: no columns.
  CHECK(lfm::light_field_matrix(lf, 3).column_count() == 0);
  // Every corner of the unseen triangle with views has its fill; the seen triangle none.
  const auto all = lfm::unseen_textures(lf);
  CHECK(all[0].empty());
  CHECK(all[3] == fill);          // triangle 1, corner 0 = vertex 1
  CHECK(all[4].empty());          // corner 1 = vertex 3: its map has no views
  CHECK(all[5] == lfm::unseen_texture(lf, 2, 1));
}
