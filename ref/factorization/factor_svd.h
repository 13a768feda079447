// The truncated SVD kernels: dense (Eigen BDCSVD) and fast (randomized subspace iteration).
// Internal to the factorization stage: factorization.h's factorize() is the interface; see
// factor_detail.h for the contract every kernel keeps (input scaled to max 1, exactly K
// columns, normalization left to the caller).
#pragma once

#include "ref/factorization/factor_detail.h"
#include "ref/factorization/factor_options.h"

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace lfm::factor::detail {

RawFactors svd_dense(const Eigen::MatrixXd& a, int k, const FactorOptions& opts, double scale);
RawFactors svd_fast(const Eigen::MatrixXd& a, int k, const FactorOptions& opts, double scale);
// The same iteration on A = s b, multiplying by s and b in turn (A is formed only for the
// dense fallbacks); equals svd_fast(s * b) up to rounding.
RawFactors svd_fast_product(const Eigen::MatrixXd& s, const Eigen::SparseMatrix<double>& b, int k,
                            const FactorOptions& opts, double scale);
// The svd solver the options ask for (used by nmf for its NNDSVD start too).
RawFactors svd(const Eigen::MatrixXd& a, int k, const FactorOptions& opts, double scale);

}  // namespace lfm::factor::detail
