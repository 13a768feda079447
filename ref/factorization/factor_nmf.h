// The NMF kernel: HALS or multiplicative updates from an NNDSVD or random start.
// Internal to the factorization stage: factorization.h's factorize() is the interface; see
// factor_detail.h for the contract every kernel keeps (input scaled to max 1, exactly K
// columns, normalization left to the caller).
#pragma once

#include "ref/factorization/factor_detail.h"
#include "ref/factorization/factor_options.h"

#include <Eigen/Core>

namespace lfm::factor::detail {

RawFactors nmf(const Eigen::MatrixXd& a, int k, const FactorOptions& opts, double scale);

}  // namespace lfm::factor::detail
