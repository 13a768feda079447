#include "ref/resampling/decomposition.h"

#include "raster/parallel.h"
#include "ref/resampling/unseen_surface.h"

#include <stdexcept>
#include <string>

namespace lfm {

namespace {

int corner_of(const Mesh& mesh, int vertex, int triangle) {
  const auto& tri = mesh.triangles[triangle];
  for (int k = 0; k < 3; ++k)
    if (tri[k] == vertex) return k;
  return -1;
}

double corner_hat(const TriangleTexture& tex, int corner, int texel) {
  const auto ij = texel_coords(texel, tex.size);
  return texel_hat_weights(ij[0], ij[1], tex.size)[corner];
}

void check_owner(const ResampledLightField& lf, int owner) {
  if (owner < 0 || owner >= matrix_count(lf))
    throw std::out_of_range("light-field matrix owner " + std::to_string(owner) +
                            " out of range (0.." + std::to_string(matrix_count(lf) - 1) + ")");
}

// The map's view slots as slots of triangle t's texture.
// An unseen triangle's slots are the map's own (its texture is unseen_texture's, map order).
std::vector<int> texture_slots(const ViewMap& map, const TriangleTexture& tex, int owner, int t) {
  std::vector<int> slot(map.views.size());
  for (std::size_t s = 0; s < map.views.size(); ++s) {
    slot[s] = tex.views.empty() ? static_cast<int>(s) : tex.slot_of(map.views[s]);
    if (slot[s] < 0)
      throw std::logic_error("view map of owner " + std::to_string(owner) + " uses view " +
                             std::to_string(map.views[s]) + " that does not see triangle " +
                             std::to_string(t));
  }
  return slot;
}

}  // namespace

int matrix_count(const ResampledLightField& lf) { return static_cast<int>(lf.view_maps.size()); }

double hat_weight(const ResampledLightField& lf, int vertex, int triangle, int texel) {
  const int corner = corner_of(lf.mesh, vertex, triangle);
  return corner < 0 ? 0.0 : corner_hat(lf.textures[triangle], corner, texel);
}

std::vector<MatrixRow> matrix_rows(const ResampledLightField& lf, int owner) {
  check_owner(lf, owner);
  std::vector<MatrixRow> rows;
  const bool by_vertex = lf.partition == Partition::vertex_centred;
  const std::vector<int> single{owner};
  for (int t : by_vertex ? lf.rings[owner] : single) {
    const TriangleTexture& tex = lf.textures[t];
    const int corner = by_vertex ? corner_of(lf.mesh, owner, t) : -1;
    for (int k = 0; k < tex.texels(); ++k)
      rows.push_back({t, k, corner < 0 ? 1.0f : static_cast<float>(corner_hat(tex, corner, k))});
  }
  return rows;
}

LightFieldMatrix light_field_matrix(const ResampledLightField& lf, int owner) {
  check_owner(lf, owner);
  const bool by_vertex = lf.partition == Partition::vertex_centred;
  const ViewMap& map = lf.view_maps[owner];
  LightFieldMatrix m;
  m.partition = lf.partition;
  m.owner = owner;
  m.resolution = map.resolution;
  m.rows = matrix_rows(lf, owner);
  m.columns = map.cells;
  const Eigen::Index nr = m.row_count(), nc = m.column_count();
  for (auto& ch : m.channel) ch.resize(nr, nc);
  const std::vector<int> single{owner};
  Eigen::Index row0 = 0;
  std::vector<double> hats, acc;
  std::vector<float> planar;
  for (int t : by_vertex ? lf.rings[owner] : single) {
    const TriangleTexture& tex = lf.textures[t];
    const int nk = tex.texels();
    const int corner = by_vertex ? corner_of(lf.mesh, owner, t) : -1;
    hats.resize(nk);
    for (int k = 0; k < nk; ++k) hats[k] = corner < 0 ? 1.0 : corner_hat(tex, corner, k);
    const std::vector<int> slot = texture_slots(map, tex, owner, t);
    const std::vector<float> fill = tex.views.empty() && !map.views.empty() ? unseen_texture(lf, owner, t) : std::vector<float>{};
    // The map's views of this texture, one plane per channel (planar[(s * 3 + ch) * nk + k]),
    // so that the loop over texels below reads and writes contiguous memory.
    planar.resize(map.views.size() * kLightFieldChannels * static_cast<std::size_t>(nk));
    for (std::size_t s = 0; s < map.views.size(); ++s) {
      const float* src = fill.empty() ? tex.texture(slot[s]) : fill.data() + s * kLightFieldChannels * nk;
      for (int ch = 0; ch < kLightFieldChannels; ++ch) {
        float* dst = planar.data() + (s * kLightFieldChannels + ch) * nk;
        for (int k = 0; k < nk; ++k) dst[k] = src[k * kLightFieldChannels + ch];
      }
    }
    auto plane = [&](int s, int ch) {
      return planar.data() + (static_cast<std::size_t>(s) * kLightFieldChannels + ch) * nk;
    };
    for (Eigen::Index c = 0; c < nc; ++c) {
      const CellBlend& b = map.blends[c];
      // The Delaunay, outside-hull and segment rules' three slots in one pass over the texels
      // (the general loop below gives the same bits, (w0 t0 + w1 t1) + w2 t2 in double, in
      // three passes).
      if (b.size() == 3) {
        const double w0 = b.weight[0], w1 = b.weight[1], w2 = b.weight[2];
        for (int ch = 0; ch < kLightFieldChannels; ++ch) {
          const float* t0 = plane(b.slot[0], ch);
          const float* t1 = plane(b.slot[1], ch);
          const float* t2 = plane(b.slot[2], ch);
          float* col = m.channel[ch].data() + c * nr + row0;
          for (int k = 0; k < nk; ++k)
            col[k] = static_cast<float>(hats[k] * (w0 * t0[k] + w1 * t1[k] + w2 * t2[k]));
        }
        continue;
      }
      // An MLS cell: the weighted sum in slot order, in double.
      for (int ch = 0; ch < kLightFieldChannels; ++ch) {
        acc.assign(nk, 0.0);
        for (int q = 0; q < b.size(); ++q) {
          const float* tq = plane(b.slot[q], ch);
          const double wq = b.weight[q];
          for (int k = 0; k < nk; ++k) acc[k] += wq * tq[k];
        }
        float* col = m.channel[ch].data() + c * nr + row0;
        for (int k = 0; k < nk; ++k) col[k] = static_cast<float>(hats[k] * acc[k]);
      }
    }
    row0 += nk;
  }
  return m;
}

LightFieldProduct light_field_product(const ResampledLightField& lf, int owner) {
  check_owner(lf, owner);
  const bool by_vertex = lf.partition == Partition::vertex_centred;
  const ViewMap& map = lf.view_maps[owner];
  LightFieldProduct p;
  p.partition = lf.partition;
  p.owner = owner;
  p.resolution = map.resolution;
  p.rows = matrix_rows(lf, owner);
  p.columns = map.cells;
  const Eigen::Index nr = p.row_count(), nc = p.column_count();
  const Eigen::Index nv = static_cast<Eigen::Index>(map.views.size());
  for (auto& ch : p.samples) ch.resize(nr, nv);
  const std::vector<int> single{owner};
  Eigen::Index row0 = 0;
  std::vector<double> hats;
  for (int t : by_vertex ? lf.rings[owner] : single) {
    const TriangleTexture& tex = lf.textures[t];
    const int nk = tex.texels();
    const int corner = by_vertex ? corner_of(lf.mesh, owner, t) : -1;
    hats.resize(nk);
    for (int k = 0; k < nk; ++k) hats[k] = corner < 0 ? 1.0 : corner_hat(tex, corner, k);
    const std::vector<int> slot = texture_slots(map, tex, owner, t);
    const std::vector<float> fill = tex.views.empty() && !map.views.empty() ? unseen_texture(lf, owner, t) : std::vector<float>{};
    for (Eigen::Index s = 0; s < nv; ++s) {
      const float* src = fill.empty() ? tex.texture(slot[s]) : fill.data() + s * kLightFieldChannels * nk;
      for (int ch = 0; ch < kLightFieldChannels; ++ch) {
        double* dst = p.samples[ch].col(s).data() + row0;
        for (int k = 0; k < nk; ++k) dst[k] = hats[k] * src[k * kLightFieldChannels + ch];
      }
    }
    row0 += nk;
  }
  std::vector<Eigen::Triplet<double>> weights;
  weights.reserve(static_cast<std::size_t>(nc) * 3);
  for (Eigen::Index c = 0; c < nc; ++c)
    for (int k = 0; k < map.blends[c].size(); ++k)
      if (map.blends[c].weight[k] != 0)
        weights.emplace_back(map.blends[c].slot[k], static_cast<int>(c), map.blends[c].weight[k]);
  p.blend.resize(nv, nc);
  p.blend.setFromTriplets(weights.begin(), weights.end());
  return p;
}

void for_each_product(const ResampledLightField& lf, int threads,
                      const std::function<void(const LightFieldProduct&)>& visit) {
  parallel_for(matrix_count(lf), threads, [&](int o) { visit(light_field_product(lf, o)); });
}

void for_each_matrix(const ResampledLightField& lf, int threads,
                     const std::function<void(const LightFieldMatrix&)>& visit) {
  parallel_for(matrix_count(lf), threads,
                       [&](int o) { visit(light_field_matrix(lf, o)); });
}

Decomposition CalcDecomp(const ResampledLightField& lf, int threads) {
  Decomposition d;
  d.partition = lf.partition;
  d.matrices.resize(matrix_count(lf));
  parallel_for(matrix_count(lf), threads,
                       [&](int o) { d.matrices[o] = light_field_matrix(lf, o); });
  return d;
}

std::vector<float> weighted_texture(const TriangleTexture& tex, int slot, int corner) {
  const int nk = tex.texels();
  std::vector<float> out(static_cast<std::size_t>(nk) * kLightFieldChannels);
  const float* src = tex.texture(slot);
  for (int k = 0; k < nk; ++k) {
    const double h = corner_hat(tex, corner, k);
    for (int ch = 0; ch < kLightFieldChannels; ++ch)
      out[k * kLightFieldChannels + ch] = static_cast<float>(h * src[k * kLightFieldChannels + ch]);
  }
  return out;
}

}  // namespace lfm
