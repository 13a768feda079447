// Truncated SVD: the dense reference (Eigen BDCSVD) and the fast solver, randomized block
// subspace iteration (Halko, Martinsson & Tropp 2011, "Finding structure with randomness",
// algorithm 4.4 with the Rayleigh-Ritz step of algorithm 5.1).
//
// Why this fast solver and not Lanczos on A^T A: every half step here multiplies by A or A^T
// and re-orthonormalizes (QR), so the condition number is never squared; an eigen-solver on the
// Gram matrix loses singular values below ~1.5e-8 sigma_1 (FACTS.md), which graded spectra have.
#include "ref/factorization/factor_svd.h"

#include "ref/factorization/packed_product.h"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

namespace lfm::factor::detail {

namespace {

// Rounding floor of the captured-energy test: sum sigma_i^2 is known to some tens of ulps of
// itself (measured: 11 ulps between converged steps at 1000 x 1024),
// so changes below this fraction of it are noise, not progress.
constexpr double kEnergyNoise = 64 * 2.220446049250313e-16;

void trace_svd(const FactorOptions& opts, const Eigen::MatrixXd& u, const Eigen::MatrixXd& v,
               const Eigen::VectorXd& s, double scale) {
  if (!opts.trace) return;
  TraceStep step;
  step.kind = TraceStep::Kind::svd_result;
  step.values = s * scale;
  step.surface = u;
  step.view = v;
  opts.trace(step);
}

// Golub & Van Loan, Matrix Computations (4th ed.), section 8.6.3 / table 8.6.1: R-SVD with
// thin U and V costs about 6 m n^2 + 20 n^3 for m >= n.
double dense_svd_flops(double m, double n) {
  if (m < n) std::swap(m, n);
  return 6 * m * n * n + 20 * n * n * n;
}

}  // namespace

RawFactors svd_dense(const Eigen::MatrixXd& a, int k, const FactorOptions& opts, double scale) {
  Eigen::BDCSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::Index r = std::min<Eigen::Index>(k, svd.singularValues().size());
  RawFactors out;
  out.surface = Eigen::MatrixXd::Zero(a.rows(), k);
  out.view = Eigen::MatrixXd::Zero(a.cols(), k);
  out.surface.leftCols(r) = svd.matrixU().leftCols(r);
  out.view.leftCols(r) = svd.matrixV().leftCols(r) * svd.singularValues().head(r).asDiagonal();
  out.singular_values = svd.singularValues().head(r);
  out.converged = true;
  out.flops = dense_svd_flops(static_cast<double>(a.rows()), static_cast<double>(a.cols()));
  if (k > std::min(a.rows(), a.cols()))
    out.fallback = "K > min(rows, cols): terms beyond " +
                   std::to_string(std::min(a.rows(), a.cols())) + " are zero";
  trace_svd(opts, svd.matrixU().leftCols(r), svd.matrixV().leftCols(r), out.singular_values,
            scale);
  return out;
}

namespace {

// The matrix as the subspace iteration sees it: A X and A^T Y, and A itself for the dense
// fallbacks. Dense: the products themselves. Product A = S B (S dense, B sparse): each product
// through the two factors, S (B X) and B^T (S^T Y), never forming A.
// Every product of the iteration multiplies A and its transpose by a block of the same width,
// so their panels are packed once, at the first product (packed_product.h: Eigen's products,
// bit for bit). The factored form's S is left to Eigen: it is small (rows x kept views), its
// packing cheap, and packing it once measured slower in `lfm bench process` (9.2 s against
// 8.8 s of factorization).
class PackedFactor {
 public:
  PackedFactor(const Eigen::MatrixXd& a, bool transposed) : a_(a), transposed_(transposed) {}
  Eigen::MatrixXd times(const Eigen::MatrixXd& x) const {
    if (!packed_ || packed_->cols() != x.cols()) packed_.emplace(a_, transposed_, x.cols());
    Eigen::MatrixXd out(transposed_ ? a_.cols() : a_.rows(), x.cols());
    packed_->multiply(x, out);
    return out;
  }

 private:
  const Eigen::MatrixXd& a_;
  bool transposed_;
  mutable std::optional<PackedLeftFactor> packed_;
};

struct DenseOperator {
  const Eigen::MatrixXd& a;
  PackedFactor lhs{a, false}, lhs_t{a, true};
  Eigen::Index rows() const { return a.rows(); }
  Eigen::Index cols() const { return a.cols(); }
  Eigen::MatrixXd times(const Eigen::MatrixXd& x) const { return lhs.times(x); }
  Eigen::MatrixXd transpose_times(const Eigen::MatrixXd& y) const { return lhs_t.times(y); }
  const Eigen::MatrixXd& dense() const { return a; }
  // Flops of one product with a block of `block` columns.
  double product_flops(Eigen::Index block) const {
    return 2.0 * static_cast<double>(a.rows()) * static_cast<double>(a.cols()) *
           static_cast<double>(block);
  }
};

struct ProductOperator {
  const Eigen::MatrixXd& s;
  const Eigen::SparseMatrix<double>& b;
  Eigen::Index rows() const { return s.rows(); }
  Eigen::Index cols() const { return b.cols(); }
  Eigen::MatrixXd times(const Eigen::MatrixXd& x) const {
    const Eigen::MatrixXd bx = b * x;
    return s * bx;
  }
  Eigen::MatrixXd transpose_times(const Eigen::MatrixXd& y) const {
    const Eigen::MatrixXd sy = s.transpose() * y;
    return b.transpose() * sy;
  }
  Eigen::MatrixXd dense() const { return s * b; }
  double product_flops(Eigen::Index block) const {
    return 2.0 * (static_cast<double>(s.rows()) * static_cast<double>(s.cols()) +
                  static_cast<double>(b.nonZeros())) *
           static_cast<double>(block);
  }
};

template <class Operator>
RawFactors subspace_iteration(const Operator& a, int k, const FactorOptions& opts, double scale) {
  const Eigen::Index m = a.rows(), n = a.cols(), r = std::min(m, n);
  if (r <= k + 1) {
    RawFactors out = svd_dense(a.dense(), k, opts, scale);
    out.fallback = "dense: min(rows, cols) = " + std::to_string(r) + " <= K + 1" +
                   (out.fallback.empty() ? "" : "; " + out.fallback);
    return out;
  }
  const Eigen::Index block = std::min<Eigen::Index>(k + kSvdOversampling, r);
  const int max_steps = opts.max_iter > 0 ? opts.max_iter : kDefaultMaxIterSvd;
  const double tol = opts.tol > 0 ? opts.tol : kDefaultTolSvd;
  const double product_flops = a.product_flops(block);

  Eigen::MatrixXd q = orthonormal_basis(a.times(gaussian_start(opts.seed, n, block)));
  double flops = product_flops;
  double prev_energy = -1;
  bool converged = false;
  int steps = 0;
  Eigen::MatrixXd z;  // A^T Q, i.e. B^T for the Rayleigh-Ritz matrix B = Q^T A
  Eigen::JacobiSVD<Eigen::MatrixXd> small;
  for (;;) {
    z = a.transpose_times(q);
    flops += product_flops;
    // B^T = Uz S Vz^T, so A ~ Q B = (Q Vz) S Uz^T: Ritz values S, vectors Q Vz and Uz.
    small.compute(z, Eigen::ComputeThinU | Eigen::ComputeThinV);
    const Eigen::VectorXd& s = small.singularValues();
    double energy = 0, tail = 0;
    for (Eigen::Index i = block - 1; i >= k; --i) tail += s(i) * s(i);
    for (Eigen::Index i = k - 1; i >= 0; --i) energy += s(i) * s(i);
    if (steps >= kSvdMinPowerSteps && prev_energy >= 0 &&
        energy - prev_energy <= std::max(tol * tail, kEnergyNoise * energy)) {
      converged = true;
      break;
    }
    if (steps >= max_steps) break;
    prev_energy = energy;
    // One power step, re-orthonormalized at each half (algorithm 4.4).
    q = orthonormal_basis(a.times(orthonormal_basis(z)));
    flops += product_flops;
    ++steps;
  }
  if (!converged) {
    RawFactors out = svd_dense(a.dense(), k, opts, scale);
    out.fallback = "dense: subspace iteration did not settle in " + std::to_string(steps) +
                   " power steps";
    out.iterations = steps;
    out.flops += flops;
    return out;
  }
  RawFactors out;
  const Eigen::MatrixXd u = q * small.matrixV().leftCols(k);
  out.surface = u;
  out.view = small.matrixU().leftCols(k) * small.singularValues().head(k).asDiagonal();
  out.singular_values = small.singularValues().head(k);
  out.iterations = steps;
  out.converged = true;
  out.flops = flops;
  trace_svd(opts, u, small.matrixU().leftCols(k), out.singular_values, scale);
  return out;
}

}  // namespace

RawFactors svd_fast(const Eigen::MatrixXd& a, int k, const FactorOptions& opts, double scale) {
  return subspace_iteration(DenseOperator{a}, k, opts, scale);
}

RawFactors svd_fast_product(const Eigen::MatrixXd& s, const Eigen::SparseMatrix<double>& b, int k,
                            const FactorOptions& opts, double scale) {
  return subspace_iteration(ProductOperator{s, b}, k, opts, scale);
}

RawFactors svd(const Eigen::MatrixXd& a, int k, const FactorOptions& opts, double scale) {
  return opts.solver == SvdSolver::dense ? svd_dense(a, k, opts, scale)
                                         : svd_fast(a, k, opts, scale);
}

}  // namespace lfm::factor::detail
