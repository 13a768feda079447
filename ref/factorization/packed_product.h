// Internal to the factorization stage: a matrix product whose left factor is packed once.
//
// An iteration that multiplies one fixed matrix A by a new right-hand side at every step (HALS
// forms A H and Aᵀ W at each of its sweeps, factor_nmf.cpp) makes Eigen copy A into its packed
// panel layout at every product: `gemm_pack_lhs` was a third of the bunny's nmf time (`perf
// record -e cpu-clock` of `lfm process CAPTURE --case cases/bunny.json --method nmf`). The packing is a copy: the
// bits of the product are set by Eigen's panel kernel (`gebp_kernel`) and the blocking it runs
// under (ref/base/eigen_blocking.h). PackedLeftFactor packs A's panels once, for the blocking
// Eigen chooses for the product's shape, and then runs Eigen's own sequential GEMM loop
// (Eigen 3.4, `general_matrix_matrix_product<..., ColMajor>::run`) on them: the same kernel
// on the same panels in the same order, so `multiply` is bit for bit `a * rhs` (or
// `a.transpose() * rhs`). Shapes Eigen does not send to its GEMM (a one-column or one-row
// result goes to GEMV, a tiny one to the coefficient-based product) are passed to Eigen's
// expression as they are. tests/factor_product_test.cpp compares the bits on shapes that
// cross every one of those boundaries and several panel blocks in both directions.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <memory>
#include <vector>

namespace lfm::factor::detail {

class PackedLeftFactor {
 public:
  // Packs `a` (or its transpose, when `transposed`) as the left factor of products whose
  // right-hand sides have `rhs_cols` columns. `a` must outlive this object and stay unchanged.
  PackedLeftFactor(const Eigen::MatrixXd& a, bool transposed, Eigen::Index rhs_cols);

  // dst = L rhs, L = a or aᵀ, bit for bit Eigen's `dst.noalias() = L * rhs`. rhs must have
  // the columns given at construction and L's columns as rows.
  void multiply(const Eigen::MatrixXd& rhs, Eigen::MatrixXd& dst) const;

  // The right-hand sides' column count it was packed for.
  Eigen::Index cols() const { return cols_; }
  // Whether the products run on the packed panels (false: Eigen's expression, see above).
  bool packed() const { return packed_; }
  // The panel blocking (Eigen's kc, mc, nc for this shape); 0 when not packed.
  Eigen::Index kc() const { return kc_; }
  Eigen::Index mc() const { return mc_; }
  Eigen::Index nc() const { return nc_; }

 private:
  const Eigen::MatrixXd& a_;
  bool transposed_;
  Eigen::Index rows_, depth_, cols_;  // L is rows_ x depth_; rhs depth_ x cols_
  bool packed_ = false;
  Eigen::Index kc_ = 0, mc_ = 0, nc_ = 0;
  // Panel (i2, k2) of L at panel_offset_[i2 / mc * k_blocks + k2 / kc], in Eigen's packed
  // order, on a 64-byte boundary; the buffer is fresh memory, on huge pages
  // (ref/base/huge_pages.h).
  std::vector<std::size_t> panel_offset_;
  std::unique_ptr<double[]> panels_;
};

}  // namespace lfm::factor::detail
