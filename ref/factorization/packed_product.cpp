#include "ref/factorization/packed_product.h"

#include "ref/base/huge_pages.h"

#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <vector>

// The loop below is Eigen 3.4.0's sequential GEMM (GeneralMatrixMatrix.h,
// general_matrix_matrix_product<..., ColMajor>::run) with its panel buffer filled once;
// another Eigen may block or pack otherwise, so the version is pinned here, as the
// blocking sizes are (ref/base/eigen_blocking.h).
static_assert(EIGEN_WORLD_VERSION == 3 && EIGEN_MAJOR_VERSION == 4 && EIGEN_MINOR_VERSION == 0,
              "PackedLeftFactor reproduces Eigen 3.4.0's GEMM loop: check it against this Eigen");

namespace lfm::factor::detail {

namespace {

namespace ei = Eigen::internal;
using Index = Eigen::Index;
using Traits = ei::gebp_traits<double, double>;
using ResMapper = ei::blas_data_mapper<double, Index, Eigen::ColMajor, Eigen::Unaligned, 1>;
using RhsMapper = ei::const_blas_data_mapper<double, Index, Eigen::ColMajor>;

// Panels start on a 64-byte boundary: Eigen's kernel loads its packed left panel with
// aligned packet loads, and its own panel buffer is aligned at least that much.
constexpr std::size_t kPanelAlign = 8;  // doubles

std::size_t round_up(std::size_t n) { return (n + kPanelAlign - 1) / kPanelAlign * kPanelAlign; }

// The offsets of the blocks of an n1 x n2 matrix cut into blocks of b1 x b2 (the last ones
// smaller), stored one after the other in the order of the two loops (n1 outer), each from a
// 64-byte boundary; `size` is the doubles they take.
std::vector<std::size_t> block_offsets(Index n1, Index b1, Index n2, Index b2, std::size_t& size) {
  std::vector<std::size_t> offsets;
  size = 0;
  for (Index i = 0; i < n1; i += b1)
    for (Index j = 0; j < n2; j += b2) {
      offsets.push_back(size);
      size += round_up(static_cast<std::size_t>(std::min(i + b1, n1) - i) *
                       static_cast<std::size_t>(std::min(j + b2, n2) - j));
    }
  return offsets;
}

template <int Order>
void pack_panel(double* out, const double* data, Index stride, Index i2, Index k2, Index kc,
                Index mc) {
  using LhsMapper = ei::const_blas_data_mapper<double, Index, Order>;
  ei::gemm_pack_lhs<double, Index, LhsMapper, Traits::mr, Traits::LhsProgress,
                    typename Traits::LhsPacket4Packing, Order>
      pack;
  const LhsMapper lhs(data, stride);
  pack(out, lhs.getSubMapper(i2, k2), kc, mc);
}

}  // namespace

PackedLeftFactor::PackedLeftFactor(const Eigen::MatrixXd& a, bool transposed,
                                   Eigen::Index rhs_cols)
    : a_(a),
      transposed_(transposed),
      rows_(transposed ? a.cols() : a.rows()),
      depth_(transposed ? a.rows() : a.cols()),
      cols_(rhs_cols) {
  // Eigen's GEMM path (GeneralMatrixMatrix.h, generic_product_impl<..., GemmProduct>): not a
  // tiny product (EIGEN_GEMM_TO_COEFFBASED_THRESHOLD), not a one-column or one-row result.
  const bool tiny = depth_ + rows_ + cols_ < EIGEN_GEMM_TO_COEFFBASED_THRESHOLD;
  packed_ = !tiny && rows_ > 1 && cols_ > 1 && depth_ > 0;
  if (!packed_) return;
  ei::gemm_blocking_space<Eigen::ColMajor, double, double, Eigen::Dynamic, Eigen::Dynamic,
                          Eigen::Dynamic>
      blocking(rows_, cols_, depth_, 1, true);
  kc_ = blocking.kc();
  mc_ = std::min(rows_, blocking.mc());
  nc_ = std::min(cols_, blocking.nc());
  std::size_t size = 0;
  panel_offset_ = block_offsets(rows_, mc_, depth_, kc_, size);
  panels_ = doubles_on_huge_pages(size + kPanelAlign);
  // new double[] is aligned to 16 bytes at least; the panels are placed from the buffer's
  // first 64-byte boundary.
  const std::size_t shift =
      (kPanelAlign - (reinterpret_cast<std::uintptr_t>(panels_.get()) / sizeof(double)) %
                         kPanelAlign) % kPanelAlign;
  for (std::size_t& o : panel_offset_) o += shift;
  std::size_t p = 0;
  for (Index i2 = 0; i2 < rows_; i2 += mc_)
    for (Index k2 = 0; k2 < depth_; k2 += kc_, ++p) {
      const Index mc = std::min(i2 + mc_, rows_) - i2, kc = std::min(k2 + kc_, depth_) - k2;
      double* out = panels_.get() + panel_offset_[p];
      if (transposed_)
        pack_panel<Eigen::RowMajor>(out, a_.data(), a_.outerStride(), i2, k2, kc, mc);
      else
        pack_panel<Eigen::ColMajor>(out, a_.data(), a_.outerStride(), i2, k2, kc, mc);
    }
}

void PackedLeftFactor::multiply(const Eigen::MatrixXd& rhs, Eigen::MatrixXd& dst) const {
  eigen_assert(rhs.rows() == depth_ && rhs.cols() == cols_);
  if (!packed_) {
    if (transposed_)
      dst.noalias() = a_.transpose() * rhs;
    else
      dst.noalias() = a_ * rhs;
    return;
  }
  dst.resize(rows_, cols_);
  dst.setZero();
  ei::gemm_pack_rhs<double, Index, RhsMapper, Traits::nr, Eigen::ColMajor> pack_rhs;
  ei::gebp_kernel<double, double, Index, ResMapper, Traits::mr, Traits::nr, false, false> gebp;
  const RhsMapper rhs_map(rhs.data(), rhs.outerStride());
  const ResMapper res(dst.data(), dst.outerStride(), 1);
  // The right-hand side's panels, packed once per product (Eigen packs them again for every
  // row panel unless one panel holds all of it; the copy is the same either way).
  const Index j_blocks = (cols_ + nc_ - 1) / nc_;
  std::size_t size = 0;
  const std::vector<std::size_t> rhs_offset = block_offsets(depth_, kc_, cols_, nc_, size);
  Eigen::Matrix<double, Eigen::Dynamic, 1> rhs_panels(static_cast<Index>(size));
  std::size_t q = 0;
  for (Index k2 = 0; k2 < depth_; k2 += kc_)
    for (Index j2 = 0; j2 < cols_; j2 += nc_, ++q)
      pack_rhs(rhs_panels.data() + rhs_offset[q], rhs_map.getSubMapper(k2, j2),
               std::min(k2 + kc_, depth_) - k2, std::min(j2 + nc_, cols_) - j2);
  std::size_t p = 0;
  for (Index i2 = 0; i2 < rows_; i2 += mc_) {
    const Index mc = std::min(i2 + mc_, rows_) - i2;
    for (Index k2 = 0, kb = 0; k2 < depth_; k2 += kc_, ++kb, ++p) {
      const Index kc = std::min(k2 + kc_, depth_) - k2;
      for (Index j2 = 0, jb = 0; j2 < cols_; j2 += nc_, ++jb) {
        const Index nc = std::min(j2 + nc_, cols_) - j2;
        gebp(res.getSubMapper(i2, j2), panels_.get() + panel_offset_[p],
             rhs_panels.data() + rhs_offset[static_cast<std::size_t>(kb * j_blocks + jb)], mc,
             kc, nc, 1.0);
      }
    }
  }
}

}  // namespace lfm::factor::detail
