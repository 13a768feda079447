// Internal to the factorization stage (ref/factorization/factor_*.cpp): what the method
// kernels (factor_svd.h, factor_nmf.h, factor_power.h) return, and the small numerical
// helpers they share (defined in factor_detail.cpp). Not part of the stage's interface (see factorization.h).
//
// Every kernel receives A already scaled by an exact power of two so that max|a_ij| lies in
// [0.5, 1): squares of the entries can neither overflow nor (for the large entries) underflow,
// which is what lets the same code run on 1e-300-scale and 1e+300-scale matrices. `scale` is
// that power of two's inverse (A_input = scale * a): kernels use it only to report trace
// values in the input's scale. Kernels return exactly K columns (zero columns where a term
// does not exist) and leave normalization, ordering and signs to factorization.cpp.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace lfm::factor::detail {

struct RawFactors {
  Eigen::MatrixXd surface;  // rows x K
  Eigen::MatrixXd view;     // cols x K
  int iterations = 0;
  std::vector<int> term_iterations;
  bool converged = true;
  std::string fallback;
  std::string note;
  Eigen::VectorXd singular_values;
  double flops = 0;
};

// Deterministic random numbers: std::mt19937_64 raw draws turned into doubles here, because
// the std:: distributions' output is implementation-defined.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : gen_(seed) {}
  // Uniform in [0, 1): the top 53 bits of one draw.
  double uniform() { return static_cast<double>(gen_() >> 11) * 0x1.0p-53; }
  // Standard normal by Box-Muller (one value per call; the pair's second value is dropped
  // to keep the sequence a plain function of the draw count).
  double normal();
  Eigen::MatrixXd normal_matrix(Eigen::Index rows, Eigen::Index cols);

 private:
  std::mt19937_64 gen_;
};

// Rng(seed).normal_matrix(rows, cols), from a per-thread memo of the seed's draws: the matrix
// is the first rows x cols normals of the seed's sequence in column order, whatever its shape,
// so a longer sequence serves every smaller start. The fast svd starts every matrix from the
// same seed, and Box-Muller's log and cos were 7% of the bunny's factorization time.
// Bit for bit Rng(seed).normal_matrix(rows, cols).
Eigen::MatrixXd gaussian_start(std::uint64_t seed, Eigen::Index rows, Eigen::Index cols);

// An orthonormal basis of the columns of y (thin Householder Q, rows x cols; rank-deficient
// columns still give orthonormal columns, so no division by zero can occur).
Eigen::MatrixXd orthonormal_basis(const Eigen::MatrixXd& y);

// Energy below which a term counts as empty, relative to ||A||_F^2 (A scaled to max 1):
// a few hundred ulps of a squared unit entry, i.e. pure rounding.
inline constexpr double kEmptyTermEnergy = 1e-28;

}  // namespace lfm::factor::detail
