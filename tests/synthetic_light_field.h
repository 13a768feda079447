// Hand-made light fields for the tiling, bundle and render tests: a flat grid of quads whose
// every texel, view and view-map point is chosen here (no capture), factorized in milliseconds.
#pragma once

#include "ref/factorization/factor_light_field.h"
#include "ref/resampling/resampling.h"
#include "ref/resampling/view_resampling.h"

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace lfm::test {

inline double unit(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

// A grid of nx x ny unit quads in the plane z = 0, two triangles each (counter-clockwise seen
// from +z), size classes cycling through {2, 4, 8}; six views see every triangle (random
// textures in [0, gain)); the view maps are built from random points in the unit disk.
// blind_vertex: vertex 0's map has no views (a matrix without columns, as on real data where
// no view sees a whole ring).
inline ResampledLightField grid_field(Partition p, double gain, std::uint64_t seed,
                                      bool blind_vertex = false, int nx = 3, int ny = 2) {
  std::mt19937_64 g(seed);
  ResampledLightField lf;
  lf.partition = p;
  lf.views = 6;
  lf.view_resolution = 8;
  lf.sizes = {2, 4, 8};
  for (int y = 0; y <= ny; ++y)
    for (int x = 0; x <= nx; ++x) lf.mesh.vertices.emplace_back(x, y, 0);
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      const int a = y * (nx + 1) + x, b = a + 1, c = a + nx + 2, d = a + nx + 1;
      lf.mesh.triangles.push_back({a, b, c});
      lf.mesh.triangles.push_back({a, c, d});
    }
  lf.rings = vertex_rings(lf.mesh);
  const int nt = static_cast<int>(lf.mesh.triangles.size());
  lf.textures.resize(nt);
  for (int t = 0; t < nt; ++t) {
    TriangleTexture& tex = lf.textures[t];
    tex.size = lf.sizes[t % 3];
    tex.views = {0, 1, 2, 3, 4, 5};
    tex.largest_view = 0;
    tex.longest_edge_px = tex.size - 1;
    tex.samples.resize(tex.views.size() * tex.texels() * 3);
    for (float& v : tex.samples) v = static_cast<float>(gain * unit(g));
  }
  lf.value_min = 0;
  lf.value_max = static_cast<float>(gain);
  const int owners = p == Partition::vertex_centred ? static_cast<int>(lf.mesh.vertices.size()) : nt;
  for (int o = 0; o < owners; ++o) {
    std::vector<int> views = {0, 1, 2, 3, 4, 5};
    if (blind_vertex && o == 0) views.clear();
    std::vector<Eigen::Vector2d> pts;
    for (std::size_t k = 0; k < views.size(); ++k) {
      const double a = unit(g) * 6.283185307179586, r = 0.95 * std::sqrt(unit(g));
      pts.push_back({r * std::cos(a), r * std::sin(a)});
    }
    lf.view_maps.push_back(build_view_map(views, pts, lf.view_resolution));
  }
  return lf;
}

inline LightFieldFactors factor_field(const ResampledLightField& lf, factor::Method m, int rank) {
  FactorLightFieldOptions fo;
  fo.factor.method = m;
  fo.factor.rank = rank;
  fo.factor.compute_bound = false;
  if (m == factor::Method::nmf) {  // the pipeline's stopping rule is looser; this is plenty
    fo.factor.tol = 1e-4;
    fo.factor.max_iter = 200;
  }
  return FactorLightField(lf, fo);
}

}  // namespace lfm::test
