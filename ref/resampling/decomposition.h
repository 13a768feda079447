// Stage CalcDecomp, first half: the light-field matrices that the factorization (factorization.h)
// approximates. LFM paper (Chen et al. 2002), sections 3.1-3.2: the surface light field is
// partitioned over the mesh by the vertices' hat functions, and each part is a matrix whose rows
// are surface texels and whose columns are view directions.
//
// Vertex-centred (the paper's partitioning): vertex v's matrix F_v, one per colour channel,
//   rows:    the texels of v's ring triangles, triangle by triangle in ascending triangle index
//            (ResampledLightField::rings[v]), each triangle's texels in texel order
//            (resampling.h: index(i, j) = j S - j (j - 1) / 2 + i); every texel of the
//            triangle is a row, including those on the far edge, whose hat weight is 0.
//   columns: the used cells of v's view map (view_resampling.h), ascending cell index
//            (j N + i); a map with fallback no_views has no columns.
//   entry:   F_v(row(t, k), col(c)) = hat_v(t, k) * sum_s w_s(c) * T_t[view slot s](k)
//            where hat_v(t, k) is texel k's barycentric weight for v's corner in t, and w_s(c)
//            the cell's blend of views (T_t the resampled texture of triangle t).
// For one triangle the three hat weights of each texel sum to 1, so the three weighted parts
// (the rows of t in F_a, F_b, F_c, all evaluated for the same view) sum back to its texture.
//
// Triangle-centred (to show the seams it causes): triangle t's matrix, rows: t's texels in
// texel order, unweighted (hat 1); columns: the used cells of t's own view map.
//
// Each channel is an Eigen::MatrixXf (rows x columns, column-major); the factorization takes
// channel(c).cast<double>(). Matrices are assembled on demand from the ResampledLightField
// (light_field_matrix): all of them at once would be about three times the resampled samples
// times (used cells / views) (tens of GB for the bunny at N = 32), so the pipeline streams
// them (for_each_matrix) and keeps what the factorization returns.
#pragma once

#include "ref/resampling/resampling.h"

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <array>
#include <functional>
#include <vector>

namespace lfm {

// One row of a light-field matrix: texel `texel` of triangle `triangle`, weighted by `hat`.
struct MatrixRow {
  int triangle = 0;
  int texel = 0;
  float hat = 1;  // hat weight of the owner vertex (1 for triangle-centred rows)
};

struct LightFieldMatrix {
  Partition partition = Partition::vertex_centred;
  int owner = 0;                       // vertex (vertex-centred) or triangle index
  int resolution = 0;                  // view-map N (columns are cells of an N x N grid)
  std::array<Eigen::MatrixXf, kLightFieldChannels> channel;
  std::vector<MatrixRow> rows;         // one per matrix row
  std::vector<int> columns;            // view-map cell index of each column
  Eigen::Index row_count() const { return static_cast<Eigen::Index>(rows.size()); }
  Eigen::Index column_count() const { return static_cast<Eigen::Index>(columns.size()); }
};

// The same matrix in factored form, F^c = samples[c] * blend, never formed whole: the fast svd
// multiplies by the two factors in turn (factorization.h), which costs (map views + 3) per
// entry of a product instead of (used cells), and a light-field matrix has about twice as many
// used cells as its map has views (bunny, N = 16: 197 cells, about 95 views).
//   samples[c]: rows x map views, samples[c](row(t, k), s) = hat_v(t, k) * T_t[slot of view s](k)
//               in double (hat 1 for triangle-centred rows);
//   blend:      map views x columns, column col(c) holds the cell's blend weights w_s(c) at
//               its (up to three) view slots (entries of weight 0 left out).
// samples[c] * blend equals channel[c] of light_field_matrix() up to its float rounding.
struct LightFieldProduct {
  Partition partition = Partition::vertex_centred;
  int owner = 0;
  int resolution = 0;
  std::array<Eigen::MatrixXd, kLightFieldChannels> samples;
  Eigen::SparseMatrix<double> blend;
  std::vector<MatrixRow> rows;
  std::vector<int> columns;
  Eigen::Index row_count() const { return static_cast<Eigen::Index>(rows.size()); }
  Eigen::Index column_count() const { return static_cast<Eigen::Index>(columns.size()); }
};

// Number of matrices: vertices (vertex-centred) or triangles (triangle-centred).
int matrix_count(const ResampledLightField& lf);
// Rows of owner o's matrix (without assembling it).
std::vector<MatrixRow> matrix_rows(const ResampledLightField& lf, int owner);
// Assembles owner o's matrix (the partition of lf decides which kind).
LightFieldMatrix light_field_matrix(const ResampledLightField& lf, int owner);

// Owner o's matrix a column at a time, without forming it: column(ch, c, out) writes the
// entries of light_field_matrix's channel ch, column c, bit for bit (light_field_matrix is
// assembled from it). It holds the map's views of every ring texture, one plane per channel,
// about (map views x 3 x rows) floats; a consumer whose work goes column by column
// (truncation_table) then touches one column instead of the whole matrix. One object per thread.
class LightFieldColumns {
 public:
  LightFieldColumns(const ResampledLightField& lf, int owner);
  Eigen::Index rows() const { return rows_; }
  Eigen::Index cols() const { return cols_; }
  // Column c (0 <= c < cols()) of channel ch into out[0 .. rows()).
  void column(int ch, Eigen::Index c, float* out) const;

 private:
  struct Block {  // one ring triangle's rows
    Eigen::Index row0 = 0;
    int texels = 0;
    std::vector<double> hats;  // the owner's hat weight of each texel (1 triangle-centred)
    std::vector<float> planar;  // planar[(s * 3 + ch) * texels + k]: map view s's texel k
  };
  const std::vector<CellBlend>* blends_ = nullptr;
  Eigen::Index rows_ = 0, cols_ = 0;
  std::vector<Block> blocks_;
  mutable std::vector<const float*> planes_;  // an MLS cell's slots' planes
};

// Owner o's matrix in factored form (see LightFieldProduct).
LightFieldProduct light_field_product(const ResampledLightField& lf, int owner);

// Calls visit(matrix) for every owner, `threads` at a time; visit must be thread-safe (it
// receives the owners in no fixed order; everything it is given is deterministic).
void for_each_matrix(const ResampledLightField& lf, int threads,
                     const std::function<void(const LightFieldMatrix&)>& visit);
// The same with every matrix in factored form (what the pipeline's factorization takes).
void for_each_product(const ResampledLightField& lf, int threads,
                      const std::function<void(const LightFieldProduct&)>& visit);

// All matrices at once, in owner order (small cases, tests).
struct Decomposition {
  Partition partition = Partition::vertex_centred;
  std::vector<LightFieldMatrix> matrices;
};
Decomposition CalcDecomp(const ResampledLightField& lf, int threads = 1);

// Hat weight of the corner of triangle t that is vertex v at texel k (0 if v is not a corner).
double hat_weight(const ResampledLightField& lf, int vertex, int triangle, int texel);

// The weighted part of a texture: out[k * 3 + ch] = hat_corner(k) * texture[k * 3 + ch], in
// float, exactly as the vertex-centred rows are weighted.
std::vector<float> weighted_texture(const TriangleTexture& tex, int slot, int corner);

}  // namespace lfm
