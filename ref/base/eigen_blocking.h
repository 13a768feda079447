#pragma once
// One summation order for Eigen's matrix products on every machine.
//
// Eigen's products (Eigen 3.4, Core/products/GeneralBlockPanelKernel.h,
// evaluateProductBlockingSizesHeuristic) cut the inner dimension of a product into blocks of kc
// terms: each block's sum is formed in registers and then added to the result, block after
// block. kc follows the L1 data cache size that Eigen reads from CPUID at its first product:
// max_kc = (L1 - mr nr 8) / ((mr + nr) 8), rounded down to a multiple of 8, then balanced over
// the blocks. In the portable SSE2 build (mr = nr = 4 doubles) a 48 KiB L1 gives max_kc = 760
// and a 32 KiB one 504. A dot product longer than that, as the fast svd's S^T Y and the Gram
// matrix S^T S over a vertex ring's texels are, then sums in another order on another
// machine, and the factors, the bundle and every image rendered from it differ in their last
// bits. Every other blocked product (triangular, self-adjoint, the QRs' block updates) reads the
// same sizes.
//
// pin_eigen_blocking() sets the sizes Eigen uses to the constants below, those of the machine
// the golden files and the measured bundles were made on (the L1 and L2 that Eigen reads there;
// its L3 only has to be nonzero for a single-threaded product). With them every product sums
// in one order on any x86-64 machine running this build: the same compiler flags, the same
// Eigen. The factorization stage calls it at its entry points (factorize, FactorLightField,
// truncation_table, truncation_errors), the `lfm` program at its start. A program that changes
// Eigen's cache sizes gets lfm's back at the factorization's next entry point.
#include <cstddef>

namespace lfm {

inline constexpr std::ptrdiff_t kEigenL1Bytes = 48 * 1024;
inline constexpr std::ptrdiff_t kEigenL2Bytes = 1024 * 1024;
inline constexpr std::ptrdiff_t kEigenL3Bytes = 32 * 1024 * 1024;

// Sets Eigen's cache sizes to kEigenL1Bytes, kEigenL2Bytes and kEigenL3Bytes where they differ
// (under a lock; a call that finds them pinned only reads them). Call it before products run on
// other threads: Eigen reads the sizes without a lock.
void pin_eigen_blocking();

}  // namespace lfm
