// The factorization stage's front door: input checks, exact power-of-two scaling, the choice
// of kernel, and the normalization every method shares (unit surface columns, scale in the
// view factor, terms by energy, kSignRule). See factorization.h.
#include "ref/factorization/factorization.h"

#include "ref/factorization/factor_detail.h"
#include "ref/factorization/factor_nmf.h"
#include "ref/factorization/factor_power.h"
#include "ref/factorization/factor_svd.h"

#include <Eigen/QR>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace lfm::factor {

namespace {

template <class Matrix>
void check_input(const Matrix& a, int rank) {
  if (rank < 1)
    throw std::invalid_argument("rank K = " + std::to_string(rank) +
                                " is not allowed: ask for K >= 1 terms");
  if (a.rows() == 0 || a.cols() == 0)
    throw std::invalid_argument("empty matrix (" + std::to_string(a.rows()) + " x " +
                                std::to_string(a.cols()) + "): nothing to factorize");
  if (a.allFinite()) return;  // one vectorized pass; the loop below only names the entry
  for (Eigen::Index j = 0; j < a.cols(); ++j)
    for (Eigen::Index i = 0; i < a.rows(); ++i)
      if (!std::isfinite(a(i, j))) {
        std::ostringstream os;
        os << "matrix entry (row " << i + 1 << ", column " << j + 1 << ") is " << a(i, j)
           << ": every entry must be finite (fix the data or the resampling that wrote it)";
        throw std::invalid_argument(os.str());
      }
}

// The power of two that brings max|a| into [0.5, 1); 1 for the zero matrix.
template <class Matrix>
double power_of_two_scale(const Matrix& a) {
  const double m = static_cast<double>(a.cwiseAbs().maxCoeff());
  if (m == 0) return 1;
  int e = 0;
  std::frexp(m, &e);  // m = f * 2^e, f in [0.5, 1)
  return std::ldexp(1.0, e);
}

// Index of the entry of largest magnitude, ties to the lowest index; -1 if all zero.
Eigen::Index sign_pivot(const Eigen::VectorXd& x) {
  Eigen::Index best = -1;
  double best_abs = 0;
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (std::abs(x(i)) > best_abs) {
      best_abs = std::abs(x(i));
      best = i;
    }
  return best;
}

// Unit surface columns, scale into the view, kSignRule, descending energy (stable), and
// empty terms set exactly to zero.
void normalize(Eigen::MatrixXd& surface, Eigen::MatrixXd& view, std::vector<double>& energy,
               double a_energy) {
  const Eigen::Index k = surface.cols();
  for (Eigen::Index t = 0; t < k; ++t) {
    const double sn = surface.col(t).norm();
    const double vn = view.col(t).norm();
    // Guarded division: a term with a zero side is an empty term.
    if (!(sn > 0) || !(vn > 0) || sn * vn * sn * vn <= detail::kEmptyTermEnergy * a_energy) {
      surface.col(t).setZero();
      view.col(t).setZero();
      continue;
    }
    surface.col(t) /= sn;
    view.col(t) *= sn;
    Eigen::Index p = sign_pivot(view.col(t));
    if (p >= 0 && view(p, t) < 0) {
      view.col(t) = -view.col(t);
      surface.col(t) = -surface.col(t);
    }
  }
  std::vector<int> order(static_cast<size_t>(k));
  std::iota(order.begin(), order.end(), 0);
  std::vector<double> e(static_cast<size_t>(k));
  for (Eigen::Index t = 0; t < k; ++t) e[t] = view.col(t).squaredNorm() / a_energy;
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return e[x] > e[y]; });
  Eigen::MatrixXd s2(surface.rows(), k), v2(view.rows(), k);
  energy.assign(static_cast<size_t>(k), 0.0);
  for (Eigen::Index t = 0; t < k; ++t) {
    s2.col(t) = surface.col(order[t]);
    v2.col(t) = view.col(order[t]);
    energy[t] = e[order[t]];
  }
  surface = std::move(s2);
  view = std::move(v2);
}

// ||A - S V^T||_F from column blocks: the residual is never formed whole (a rows x cols
// temporary per call costs more than the product on large matrices); fixed block order keeps
// the sum deterministic.
double residual_norm(const Eigen::MatrixXd& a, const Eigen::MatrixXd& s, const Eigen::MatrixXd& v) {
  constexpr Eigen::Index kBlock = 64;
  Eigen::MatrixXd block(a.rows(), std::min<Eigen::Index>(kBlock, a.cols()));
  double sum = 0;
  for (Eigen::Index j = 0; j < a.cols(); j += kBlock) {
    const Eigen::Index w = std::min(kBlock, a.cols() - j);
    block.leftCols(w) = a.middleCols(j, w);
    block.leftCols(w).noalias() -= s * v.middleRows(j, w).transpose();
    sum += block.leftCols(w).squaredNorm();
  }
  return std::sqrt(sum);
}

}  // namespace

double relative_error(const Eigen::MatrixXd& a, const Eigen::MatrixXd& surface,
                      const Eigen::MatrixXd& view) {
  const double inv = 1.0 / power_of_two_scale(a);
  const Eigen::MatrixXd as = a * inv;
  const double an = as.norm();
  const double rn = residual_norm(as, surface, view * inv);
  if (an == 0) return rn == 0 ? 0.0 : 1.0;
  return rn / an;
}

double eckart_young_bound(const Eigen::MatrixXd& a, int rank) {
  const Eigen::MatrixXd as = a * (1.0 / power_of_two_scale(a));
  const double an2 = as.squaredNorm();
  if (an2 == 0) return 0;
  Eigen::BDCSVD<Eigen::MatrixXd> svd(as);  // values only
  const Eigen::VectorXd& sv = svd.singularValues();
  double tail = 0;
  // Sum the tail from the smallest value up: the ordered sum keeps the small terms.
  for (Eigen::Index i = sv.size() - 1; i >= rank; --i) tail += sv(i) * sv(i);
  return std::sqrt(tail / an2);
}

namespace {

// factorize() for double or float input: float entries widen exactly, so both give the
// same bits as the double matrix; the float path saves the caller a widened copy.
// max |a_ij| over the matrix, and whether every entry is finite, in one pass without
// branches (the compiler vectorizes it; check_input names a bad entry afterwards).
template <class Matrix>
double max_abs_checked(const Matrix& a, bool& finite) {
  using Scalar = typename Matrix::Scalar;
  const Scalar* p = a.data();
  const Eigen::Index n = a.size();
  Scalar best = 0;
  int bad = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Scalar v = std::abs(p[i]);
    bad |= !(v <= std::numeric_limits<Scalar>::max());  // Inf and NaN
    best = v > best ? v : best;
  }
  finite = bad == 0;
  return static_cast<double>(best);
}

template <class Matrix>
Factorization factorize_scaled(const Matrix& a_in, const FactorOptions& opts) {
  bool finite = false;
  const double max_abs = a_in.size() > 0 ? max_abs_checked(a_in, finite) : 0.0;
  if (!finite || opts.rank < 1 || a_in.size() == 0) check_input(a_in, opts.rank);  // throws
  const int k = opts.rank;
  // The power of two that brings max|a| into [0.5, 1); 1 for the zero matrix.
  double scale = 1;
  if (max_abs > 0) {
    int e = 0;
    std::frexp(max_abs, &e);  // max_abs = f * 2^e, f in [0.5, 1)
    scale = std::ldexp(1.0, e);
  }
  // Exact: a power of two (subnormals aside); a multiply, as a division costs ten times more.
  const Eigen::MatrixXd a = a_in.template cast<double>() * (1.0 / scale);
  const double a_energy = a.squaredNorm();

  Factorization f;
  f.diag.method = std::string(to_string(opts.method));
  f.diag.rank = k;
  detail::RawFactors raw;
  if (a_energy == 0) {
    raw.surface = Eigen::MatrixXd::Zero(a.rows(), k);
    raw.view = Eigen::MatrixXd::Zero(a.cols(), k);
    raw.converged = true;
    raw.fallback = "zero matrix: every term is zero";
    raw.singular_values = Eigen::VectorXd::Zero(std::min<Eigen::Index>(k, a.cols()));
    if (opts.method == Method::power) raw.term_iterations.assign(static_cast<size_t>(k), 0);
  } else {
    switch (opts.method) {
      case Method::svd: raw = detail::svd(a, k, opts, scale); break;
      case Method::nmf: raw = detail::nmf(a, k, opts, scale); break;
      case Method::power: raw = detail::power(a, k, opts, scale); break;
    }
  }
  switch (opts.method) {
    case Method::svd: f.diag.solver = std::string(to_string(opts.solver)); break;
    case Method::nmf: f.diag.solver = std::string(to_string(opts.nmf_algo)); break;
    case Method::power: f.diag.solver = "power"; break;
  }
  // The "never NaN" promise is kept by the kernels (guarded divisions), not by hiding: a
  // kernel that produced a non-finite value is a bug, reported here before normalize() could
  // mistake a NaN column for an empty term.
  if (!raw.surface.allFinite() || !raw.view.allFinite())
    throw std::runtime_error("factorization (" + std::string(to_string(opts.method)) +
                             ") produced a non-finite value: please report this matrix");
  // Structural zeros: a zero row (column) of A is zero in every optimal surface (view) factor
  // of every method here (u = A v / sigma; NMF and power likewise), but rounding in the QR and
  // SVD steps leaves ~1e-17 there. Restore the exact zeros, so a zero row stays zero.
  // One column-major pass (row-wise tests would stride through the whole matrix per row),
  // without branches, so the compiler can vectorize it.
  std::vector<char> row_nonzero(static_cast<size_t>(a.rows()), 0);
  for (Eigen::Index j = 0; j < a.cols(); ++j) {
    const double* col = a.col(j).data();
    char col_nonzero = 0;
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
      const char nz = col[i] != 0;
      row_nonzero[static_cast<size_t>(i)] |= nz;
      col_nonzero |= nz;
    }
    if (!col_nonzero) raw.view.row(j).setZero();
  }
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    if (!row_nonzero[static_cast<size_t>(i)]) raw.surface.row(i).setZero();
  normalize(raw.surface, raw.view, f.term_energy, a_energy == 0 ? 1.0 : a_energy);
  f.diag.iterations = raw.iterations;
  f.diag.term_iterations = raw.term_iterations;
  f.diag.converged = raw.converged;
  f.diag.fallback = raw.fallback;
  f.diag.note = raw.note;
  f.diag.flops = raw.flops;
  f.diag.singular_values = raw.singular_values * scale;
  f.diag.rel_error =
      a_energy == 0 ? 0.0 : residual_norm(a, raw.surface, raw.view) / std::sqrt(a_energy);
  // ||a_in||_F = scale ||a||_F exactly: the squares scale by a power of four, the square root
  // by a power of two.
  f.diag.norm = std::sqrt(a_energy) * scale;
  f.diag.eckart_young_bound = opts.compute_bound ? eckart_young_bound(a, k) : -1.0;
  f.surface = std::move(raw.surface);
  f.view = raw.view * scale;
  // Last line of defence for the "never NaN" promise: a kernel bug must not flow on silently.
  if (!f.surface.allFinite() || !f.view.allFinite() || !std::isfinite(f.diag.rel_error))
    throw std::runtime_error("factorization (" + f.diag.method + ", " + f.diag.solver +
                             ") produced a non-finite value: please report this matrix");
  return f;
}

}  // namespace

Factorization factorize(const Eigen::MatrixXd& a, const FactorOptions& opts) {
  return factorize_scaled(a, opts);
}

Factorization factorize(const Eigen::MatrixXf& a, const FactorOptions& opts) {
  return factorize_scaled(a, opts);
}

}  // namespace lfm::factor
