#include "ref/factorization/adaptive_rank.h"

#include "ref/base/eigen_blocking.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace lfm {

namespace {

// truncation_errors over `cols` columns of `rows` entries; column(j, col) sets the double
// vector col to column j.
template <class Column>
std::vector<double> errors_by_column(Eigen::Index rows, Eigen::Index cols, const Column& column,
                                     const Eigen::MatrixXf& surface, const Eigen::MatrixXf& view) {
  pin_eigen_blocking();  // U^T U sums over the rows in blocks (ref/base/eigen_blocking.h)
  const Eigen::Index K = surface.cols();
  if (view.cols() != K || surface.rows() != rows || view.rows() != cols)
    throw std::invalid_argument("truncation_errors: factors do not match the matrix");
  const Eigen::MatrixXd U = surface.cast<double>(), V = view.cast<double>();
  // G = U^T A (K x cols), one column of A at a time, in double.
  Eigen::MatrixXd G(K, cols);
  double norm2 = 0;
  Eigen::VectorXd col(rows);
  for (Eigen::Index j = 0; j < cols; ++j) {
    column(j, col);
    norm2 += col.squaredNorm();
    G.col(j).noalias() = U.transpose() * col;
  }
  const Eigen::MatrixXd UU = U.transpose() * U, VV = V.transpose() * V;
  std::vector<double> out(static_cast<std::size_t>(K) + 1);
  double cross = 0, self = 0;  // sum_{i<k} u_i^T A v_i; ||sum_{i<k} u_i v_i^T||^2
  out[0] = std::sqrt(norm2);
  for (Eigen::Index k = 0; k < K; ++k) {
    cross += G.row(k).dot(V.col(k));
    for (Eigen::Index l = 0; l < k; ++l) self += 2 * UU(k, l) * VV(k, l);
    self += UU(k, k) * VV(k, k);
    out[static_cast<std::size_t>(k) + 1] = std::sqrt(std::max(0.0, norm2 - 2 * cross + self));
  }
  return out;
}

}  // namespace

std::vector<double> truncation_errors(const Eigen::MatrixXf& a, const Eigen::MatrixXf& surface,
                                      const Eigen::MatrixXf& view) {
  return errors_by_column(
      a.rows(), a.cols(), [&](Eigen::Index j, Eigen::VectorXd& col) { col = a.col(j).cast<double>(); }, surface,
      view);
}

std::vector<double> truncation_errors(const LightFieldColumns& a, int ch, const Eigen::MatrixXf& surface,
                                      const Eigen::MatrixXf& view) {
  Eigen::VectorXf entries(a.rows());
  return errors_by_column(
      a.rows(), a.cols(),
      [&](Eigen::Index j, Eigen::VectorXd& col) {
        a.column(ch, j, entries.data());
        col = entries.cast<double>();
      },
      surface, view);
}

bool meets_target(const RankTarget& target, const std::array<double, kLightFieldChannels>& error,
                  const std::array<double, kLightFieldChannels>& norm, double entries) {
  double e2 = 0, n2 = 0;
  for (int c = 0; c < kLightFieldChannels; ++c) {
    e2 += error[c] * error[c];
    n2 += norm[c] * norm[c];
  }
  switch (target.kind) {
    case RankTarget::Kind::none: return false;
    case RankTarget::Kind::rel_error: return e2 <= target.value * target.value * n2;
    case RankTarget::Kind::psnr: {
      // 10 log10(1 / mse) >= P  <=>  mse <= 10^(-P/10); an empty matrix meets any target.
      if (entries <= 0) return true;
      return e2 / (kLightFieldChannels * entries) <= std::pow(10.0, -target.value / 10.0);
    }
  }
  return false;
}

int choose_rank(const RankTarget& target,
                const std::array<std::vector<double>, kLightFieldChannels>& errors,
                const std::array<double, kLightFieldChannels>& norm, double entries) {
  const int K = static_cast<int>(errors[0].size()) - 1;
  for (int k = 0; k < K; ++k) {
    std::array<double, kLightFieldChannels> e{};
    for (int c = 0; c < kLightFieldChannels; ++c) e[c] = errors[c][static_cast<std::size_t>(k)];
    if (meets_target(target, e, norm, entries)) return k;
  }
  return K;
}

bool is_capped(const RankTarget& target, int k, int max_rank,
               const std::array<double, kLightFieldChannels>& error,
               const std::array<double, kLightFieldChannels>& norm, double entries) {
  return target.active() && k == max_rank && !meets_target(target, error, norm, entries);
}

RankTarget rank_target_error(double e) {
  if (!(e > 0 && e < 1))
    throw std::invalid_argument("--target-error must be a relative error in (0, 1), got " +
                                std::to_string(e));
  return {RankTarget::Kind::rel_error, e};
}

RankTarget rank_target_psnr(double p) {
  if (!(p > 0 && p <= 200))
    throw std::invalid_argument("--target-psnr must be in (0, 200] dB, got " + std::to_string(p));
  return {RankTarget::Kind::psnr, p};
}

std::string to_string(const RankTarget& t) {
  std::ostringstream s;
  s.precision(6);
  switch (t.kind) {
    case RankTarget::Kind::none: return "";
    case RankTarget::Kind::rel_error: s << "error=" << t.value; break;
    case RankTarget::Kind::psnr: s << "psnr=" << t.value; break;
  }
  return s.str();
}

}  // namespace lfm
