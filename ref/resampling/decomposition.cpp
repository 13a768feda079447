#include "ref/resampling/decomposition.h"

#include "raster/parallel.h"
#include "ref/resampling/unseen_surface.h"

#include <stdexcept>
#include <string>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace lfm {

namespace {

// Texels whose MLS sums LightFieldColumns::column keeps in registers at once on SSE2 (8
// doubles: four registers); the same products and sums, in the same order, as one texel at a
// time, which is what the remaining texels and other machines take.
constexpr int kColumnTile = 8;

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

LightFieldColumns::LightFieldColumns(const ResampledLightField& lf, int owner) {
  check_owner(lf, owner);
  const bool by_vertex = lf.partition == Partition::vertex_centred;
  const ViewMap& map = lf.view_maps[owner];
  blends_ = &map.blends;
  cols_ = static_cast<Eigen::Index>(map.cells.size());
  const std::vector<int> single{owner};
  for (int t : by_vertex ? lf.rings[owner] : single) {
    const TriangleTexture& tex = lf.textures[t];
    Block b;
    b.row0 = rows_;
    b.texels = tex.texels();
    const int nk = b.texels;
    const int corner = by_vertex ? corner_of(lf.mesh, owner, t) : -1;
    b.hats.resize(nk);
    for (int k = 0; k < nk; ++k) b.hats[k] = corner < 0 ? 1.0 : corner_hat(tex, corner, k);
    const std::vector<int> slot = texture_slots(map, tex, owner, t);
    const std::vector<float> fill = tex.views.empty() && !map.views.empty() ? unseen_texture(lf, owner, t) : std::vector<float>{};
    // The map's views of this texture, one plane per channel (planar[(s * 3 + ch) * nk + k]),
    // so that the loops over texels below read contiguous memory.
    b.planar.resize(map.views.size() * kLightFieldChannels * static_cast<std::size_t>(nk));
    for (std::size_t s = 0; s < map.views.size(); ++s) {
      const float* src = fill.empty() ? tex.texture(slot[s]) : fill.data() + s * kLightFieldChannels * nk;
      for (int ch = 0; ch < kLightFieldChannels; ++ch) {
        float* dst = b.planar.data() + (s * kLightFieldChannels + ch) * nk;
        for (int k = 0; k < nk; ++k) dst[k] = src[k * kLightFieldChannels + ch];
      }
    }
    rows_ += nk;
    blocks_.push_back(std::move(b));
  }
}

void LightFieldColumns::column(int ch, Eigen::Index c, float* out) const {
  const CellBlend& b = (*blends_)[static_cast<std::size_t>(c)];
  for (const Block& blk : blocks_) {
    const int nk = blk.texels;
    const double* hats = blk.hats.data();
    auto plane = [&](int s) {
      return blk.planar.data() + (static_cast<std::size_t>(s) * kLightFieldChannels + ch) * nk;
    };
    float* col = out + blk.row0;
    // The Delaunay, outside-hull and segment rules' three slots in one pass over the texels
    // (the general loop below gives the same bits, (w0 t0 + w1 t1) + w2 t2 in double, in
    // three passes).
    if (b.size() == 3) {
      const double w0 = b.weight[0], w1 = b.weight[1], w2 = b.weight[2];
      const float* t0 = plane(b.slot[0]);
      const float* t1 = plane(b.slot[1]);
      const float* t2 = plane(b.slot[2]);
      for (int k = 0; k < nk; ++k)
        col[k] = static_cast<float>(hats[k] * (w0 * t0[k] + w1 * t1[k] + w2 * t2[k]));
      continue;
    }
    // An MLS cell: the weighted sum in slot order, in double, kColumnTile texels at a time in
    // registers (each texel's sum is the same sequence of products and additions).
    const int slots = b.size();
    planes_.resize(static_cast<std::size_t>(slots));
    for (int q = 0; q < slots; ++q) planes_[q] = plane(b.slot[q]);
    const double* w = b.weight.data();
    int k = 0;
#if defined(__SSE2__)
    for (; k + kColumnTile <= nk; k += kColumnTile) {
      __m128d a0 = _mm_setzero_pd(), a1 = a0, a2 = a0, a3 = a0;
      for (int q = 0; q < slots; ++q) {
        const float* tq = planes_[q] + k;
        const __m128d wq = _mm_set1_pd(w[q]);
        const __m128 lo = _mm_loadu_ps(tq), hi = _mm_loadu_ps(tq + 4);
        a0 = _mm_add_pd(a0, _mm_mul_pd(wq, _mm_cvtps_pd(lo)));
        a1 = _mm_add_pd(a1, _mm_mul_pd(wq, _mm_cvtps_pd(_mm_movehl_ps(lo, lo))));
        a2 = _mm_add_pd(a2, _mm_mul_pd(wq, _mm_cvtps_pd(hi)));
        a3 = _mm_add_pd(a3, _mm_mul_pd(wq, _mm_cvtps_pd(_mm_movehl_ps(hi, hi))));
      }
      const double* h = hats + k;
      const __m128 f0 = _mm_movelh_ps(_mm_cvtpd_ps(_mm_mul_pd(_mm_loadu_pd(h), a0)),
                                      _mm_cvtpd_ps(_mm_mul_pd(_mm_loadu_pd(h + 2), a1)));
      const __m128 f1 = _mm_movelh_ps(_mm_cvtpd_ps(_mm_mul_pd(_mm_loadu_pd(h + 4), a2)),
                                      _mm_cvtpd_ps(_mm_mul_pd(_mm_loadu_pd(h + 6), a3)));
      _mm_storeu_ps(col + k, f0);
      _mm_storeu_ps(col + k + 4, f1);
    }
#endif
    for (; k < nk; ++k) {
      double acc = 0;
      for (int q = 0; q < slots; ++q) acc += w[q] * planes_[q][k];
      col[k] = static_cast<float>(hats[k] * acc);
    }
  }
}

namespace {

// What a matrix and its factored form say about their owner: partition, map, rows, columns.
template <class Matrix>
void describe(const ResampledLightField& lf, int owner, Matrix& m) {
  m.partition = lf.partition;
  m.owner = owner;
  m.resolution = lf.view_maps[owner].resolution;
  m.rows = matrix_rows(lf, owner);
  m.columns = lf.view_maps[owner].cells;
}

}  // namespace

LightFieldMatrix light_field_matrix(const ResampledLightField& lf, int owner) {
  const LightFieldColumns columns(lf, owner);
  LightFieldMatrix m;
  describe(lf, owner, m);
  const Eigen::Index nr = m.row_count(), nc = m.column_count();
  for (int ch = 0; ch < kLightFieldChannels; ++ch) {
    m.channel[ch].resize(nr, nc);
    for (Eigen::Index c = 0; c < nc; ++c) columns.column(ch, c, m.channel[ch].data() + c * nr);
  }
  return m;
}

LightFieldProduct light_field_product(const ResampledLightField& lf, int owner) {
  check_owner(lf, owner);
  const bool by_vertex = lf.partition == Partition::vertex_centred;
  const ViewMap& map = lf.view_maps[owner];
  LightFieldProduct p;
  describe(lf, owner, p);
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
