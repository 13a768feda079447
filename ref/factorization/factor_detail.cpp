#include "ref/factorization/factor_detail.h"

#include <Eigen/QR>

#include <cmath>
#include <cstddef>
#include <vector>

namespace lfm::factor {

namespace detail {

double Rng::normal() {
  // Box-Muller; 1 - u keeps the logarithm's argument in (0, 1].
  const double u1 = 1.0 - uniform();
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
}

Eigen::MatrixXd Rng::normal_matrix(Eigen::Index rows, Eigen::Index cols) {
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = normal();
  return m;
}

Eigen::MatrixXd gaussian_start(std::uint64_t seed, Eigen::Index rows, Eigen::Index cols) {
  // One sequence per thread and seed (a new seed restarts it); the generator continues where
  // the sequence ends, so extending it draws exactly the numbers a fresh Rng would draw next.
  struct Memo {
    bool used = false;
    std::uint64_t seed = 0;
    Rng rng{0};
    std::vector<double> draws;
  };
  thread_local Memo memo;
  if (!memo.used || memo.seed != seed) {
    memo.used = true;
    memo.seed = seed;
    memo.rng = Rng(seed);
    memo.draws.clear();
  }
  const std::size_t need = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  while (memo.draws.size() < need) memo.draws.push_back(memo.rng.normal());
  return Eigen::Map<const Eigen::MatrixXd>(memo.draws.data(), rows, cols);
}

Eigen::MatrixXd orthonormal_basis(const Eigen::MatrixXd& y) {
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(y);
  return qr.householderQ() * Eigen::MatrixXd::Identity(y.rows(), y.cols());
}

}  // namespace detail

}  // namespace lfm::factor
