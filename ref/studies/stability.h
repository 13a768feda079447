// The stability map: sweeps families of matrices (noise level, condition number, repeated
// singular values, dynamic range down to 1e-300, zero blocks) through every method and says,
// per method and case, whether it converges, degrades (error above 1.01 x the Eckart-Young
// bound plus the rounding floor), stops without meeting its own criterion while its error is
// still optimal (not_converged), or fails (an exception or a non-finite value), and which
// fallback it took. Also the matrix generators the tests and `lfm bench factor` share.
#pragma once

#include "ref/factorization/factorization.h"

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace lfm::factor {

// A = U diag(sigma) V^T with U, V Haar-random orthonormal (QR of a Gaussian matrix; Stewart
// 1980), seeded. sigma.size() <= min(rows, cols).
Eigen::MatrixXd matrix_with_spectrum(Eigen::Index rows, Eigen::Index cols,
                                     const Eigen::VectorXd& sigma, std::uint64_t seed);
// Non-negative rank-`rank` matrix W H^T (entries of W, H uniform in [0, 1)) plus non-negative
// uniform noise of amplitude `noise` times the mean entry: what a light field looks like.
Eigen::MatrixXd nonneg_low_rank(Eigen::Index rows, Eigen::Index cols, int rank, double noise,
                                std::uint64_t seed);

// "Degrades" means rel_error > kDegradeFactor * bound + kErrorFloor.
inline constexpr double kDegradeFactor = 1.01;  // the 1% margin
// A relative error computed from an explicit residual cannot resolve less than ~sqrt(mn) eps;
// 1e-12 covers the sweep's sizes with margin (Higham, Accuracy and Stability, 2nd ed., 3.5).
inline constexpr double kErrorFloor = 1e-12;

struct StabilityCase {
  std::string family;  // "noise", "condition", "repeated", "dynamic_range", "zero_blocks"
  std::string name;    // e.g. "noise=1e-2"
  double parameter = 0;
  Eigen::MatrixXd matrix;
};

struct StabilityResult {
  std::string family, name, method, solver;
  double parameter = 0;
  int rank = 0;
  std::string status;    // "converges", "not_converged", "degrades", "fails"
  bool converged = false;  // the method's own criterion
  double rel_error = 0, bound = 0;
  int iterations = 0;
  std::string fallback, note, error;  // error: the exception's text when status == fails
};

struct StabilityOptions {
  bool reduced = false;  // fewer cases and smaller matrices (the test)
  std::vector<int> ranks = {1, 4};
};

std::vector<StabilityCase> stability_cases(bool reduced);
// The methods swept: svd/dense, svd/fast, nmf/hals, nmf/mu, power.
std::vector<FactorOptions> stability_methods();
std::vector<StabilityResult> run_stability(const StabilityOptions& opts);
// `lfm stability --json`: {"degrade_factor", "error_floor", "results": [one object per result]}.
nlohmann::json stability_json(const std::vector<StabilityResult>& results);

}  // namespace lfm::factor
