#include "ref/resampling/unseen_surface.h"

#include <algorithm>
#include <iterator>
#include <stdexcept>
#include <string>

namespace lfm {

RingViewCounts ring_view_counts(const Mesh& mesh, const Visibility& vis) {
  if (vis.triangles != static_cast<int>(mesh.triangles.size()))
    throw std::invalid_argument("ring_view_counts: the visibility's triangle count differs from the mesh's");
  // vertex_map_views reads only the rings and each triangle's views.
  ResampledLightField lf;
  lf.rings = vertex_rings(mesh);
  lf.textures.resize(mesh.triangles.size());
  for (int t = 0; t < vis.triangles; ++t) lf.textures[t].views = vis.views_of_triangle(t);
  const std::size_t nv = mesh.vertices.size();
  RingViewCounts r;
  r.seen_ring.assign(nv, 0);
  r.map.assign(nv, -1);
  r.all_but_one.assign(nv, 0);
  r.missing.assign(nv, 0);
  for (std::size_t v = 0; v < nv; ++v) {
    std::vector<int> seen;
    for (int t : lf.rings[v])
      if (!lf.textures[t].views.empty()) seen.push_back(t);
    if (seen.empty()) continue;
    r.map[v] = static_cast<int>(vertex_map_views(lf, static_cast<int>(v)).size());
    const int n = static_cast<int>(seen.size());
    r.seen_ring[v] = n;
    for (int u = 0; u < vis.views; ++u) {
      int s = 0;
      for (int t : seen) s += vis(u, t);
      if (s > 0 && s >= n - 1) {
        ++r.all_but_one[v];
        r.missing[v] += n - s;
      }
    }
  }
  return r;
}

std::vector<float> unseen_texture(const ResampledLightField& lf, int vertex, int triangle) {
  const TriangleTexture& tex = lf.textures[triangle];
  if (!tex.views.empty())
    throw std::logic_error("unseen_texture: triangle " + std::to_string(triangle) + " is seen");
  const std::vector<int>& views = lf.view_maps[vertex].views;
  const int nk = tex.texels();
  std::vector<double> colour(views.size() * kLightFieldChannels, 0.0);
  int seen = 0;
  for (int t : lf.rings[vertex]) {
    const TriangleTexture& other = lf.textures[t];
    if (other.views.empty()) continue;
    const auto& tri = lf.mesh.triangles[t];
    const int S = other.size;
    const int corner_texel = tri[0] == vertex   ? texel_index(0, 0, S)
                             : tri[1] == vertex ? texel_index(S - 1, 0, S)
                                                : texel_index(0, S - 1, S);
    for (std::size_t s = 0; s < views.size(); ++s) {
      const int slot = other.slot_of(views[s]);
      if (slot < 0)
        throw std::logic_error("unseen_texture: view " + std::to_string(views[s]) + " of vertex " +
                               std::to_string(vertex) + "'s map does not see triangle " +
                               std::to_string(t));
      const float* T = other.texture(slot) + static_cast<std::size_t>(corner_texel) * kLightFieldChannels;
      for (int ch = 0; ch < kLightFieldChannels; ++ch) colour[s * kLightFieldChannels + ch] += T[ch];
    }
    ++seen;
  }
  std::vector<float> out(views.size() * static_cast<std::size_t>(nk) * kLightFieldChannels);
  for (std::size_t s = 0; s < views.size(); ++s)
    for (int ch = 0; ch < kLightFieldChannels; ++ch) {
      const float c = static_cast<float>(colour[s * kLightFieldChannels + ch] / seen);
      for (int k = 0; k < nk; ++k) out[(s * nk + k) * kLightFieldChannels + ch] = c;
    }
  return out;
}

std::vector<std::vector<float>> unseen_textures(const ResampledLightField& lf) {
  std::vector<std::vector<float>> out(lf.textures.size() * 3);
  if (lf.partition != Partition::vertex_centred) return out;
  for (std::size_t t = 0; t < lf.textures.size(); ++t)
    for (int j = 0; j < 3 && lf.textures[t].views.empty(); ++j) {
      const int v = lf.mesh.triangles[t][j];
      if (!lf.view_maps[v].views.empty()) out[3 * t + j] = unseen_texture(lf, v, static_cast<int>(t));
    }
  return out;
}

}  // namespace lfm
