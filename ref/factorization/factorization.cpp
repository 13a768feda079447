// The factorization stage's front door: input checks, exact power-of-two scaling, the choice
// of kernel, and the normalization every method shares (unit surface columns, scale in the
// view factor, terms by energy, kSignRule). See factorization.h.
#include "ref/factorization/factorization.h"

#include "ref/base/eigen_blocking.h"
#include "ref/base/huge_pages.h"
#include "ref/factorization/factor_detail.h"
#include "ref/factorization/factor_nmf.h"
#include "ref/factorization/factor_power.h"
#include "ref/factorization/factor_svd.h"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <Eigen/SparseCore>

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

// Columns are taken kResidualBlock at a time: a rows x cols residual per call costs more than
// the product on large matrices, and the block order is fixed, so the sum is deterministic.
constexpr Eigen::Index kResidualBlock = 64;

// ||A - S V^T||_F from column blocks: columns(j, w) gives columns j .. j + w - 1 of A (a
// matrix expression or a matrix), so A itself need not exist whole.
template <class Columns>
double residual_norm(Eigen::Index rows, Eigen::Index cols, const Columns& columns,
                     const Eigen::MatrixXd& s, const Eigen::MatrixXd& v) {
  Eigen::MatrixXd block(rows, std::min<Eigen::Index>(kResidualBlock, cols));
  double sum = 0;
  for (Eigen::Index j = 0; j < cols; j += kResidualBlock) {
    const Eigen::Index w = std::min(kResidualBlock, cols - j);
    block.leftCols(w) = columns(j, w);
    block.leftCols(w).noalias() -= s * v.middleRows(j, w).transpose();
    sum += block.leftCols(w).squaredNorm();
  }
  return std::sqrt(sum);
}

double residual_norm(const Eigen::MatrixXd& a, const Eigen::MatrixXd& s, const Eigen::MatrixXd& v) {
  return residual_norm(
      a.rows(), a.cols(), [&](Eigen::Index j, Eigen::Index w) { return a.middleCols(j, w); }, s, v);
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

// The power of two that brings a maximum magnitude into [0.5, 1); 1 for 0.
double scale_for(double max_abs) {
  if (!(max_abs > 0)) return 1;
  int e = 0;
  std::frexp(max_abs, &e);  // max_abs = f * 2^e, f in [0.5, 1)
  return std::ldexp(1.0, e);
}

// What the front door knows about A (scaled to max 1) before the kernel runs.
struct ScaledInput {
  double scale = 1;     // A_input = scale * A
  double energy = 0;    // ||A||_F^2
  std::vector<char> row_nonzero, col_nonzero;
};

// The zero rows and columns of a (one column-major pass without branches, so the compiler
// can vectorize it; row-wise tests would stride through the whole matrix per row), added to
// `in` for the columns from `first` on.
void mark_nonzero(const Eigen::MatrixXd& a, Eigen::Index first, ScaledInput& in) {
  for (Eigen::Index j = 0; j < a.cols(); ++j) {
    const double* col = a.col(j).data();
    char col_nonzero = 0;
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
      const char nz = col[i] != 0;
      in.row_nonzero[static_cast<size_t>(i)] |= nz;
      col_nonzero |= nz;
    }
    in.col_nonzero[static_cast<size_t>(first + j)] = col_nonzero;
  }
}

detail::RawFactors zero_factors(Eigen::Index rows, Eigen::Index cols, const FactorOptions& opts) {
  detail::RawFactors raw;
  raw.surface = Eigen::MatrixXd::Zero(rows, opts.rank);
  raw.view = Eigen::MatrixXd::Zero(cols, opts.rank);
  raw.converged = true;
  raw.fallback = "zero matrix: every term is zero";
  raw.singular_values = Eigen::VectorXd::Zero(std::min<Eigen::Index>(opts.rank, cols));
  if (opts.method == Method::power) raw.term_iterations.assign(static_cast<size_t>(opts.rank), 0);
  return raw;
}

// Everything after the kernel, shared by the dense and the product input: structural zeros,
// normalization, diagnostics. residual(surface, view) is ||A - surface view^T||_F (A scaled),
// bound() the Eckart-Young bound of A at K.
template <class Residual, class Bound>
Factorization finish(detail::RawFactors raw, const FactorOptions& opts, const ScaledInput& in,
                     const Residual& residual, const Bound& bound) {
  Factorization f;
  f.diag.method = std::string(to_string(opts.method));
  f.diag.rank = opts.rank;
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
  for (Eigen::Index j = 0; j < raw.view.rows(); ++j)
    if (!in.col_nonzero[static_cast<size_t>(j)]) raw.view.row(j).setZero();
  for (Eigen::Index i = 0; i < raw.surface.rows(); ++i)
    if (!in.row_nonzero[static_cast<size_t>(i)]) raw.surface.row(i).setZero();
  normalize(raw.surface, raw.view, f.term_energy, in.energy == 0 ? 1.0 : in.energy);
  f.diag.iterations = raw.iterations;
  f.diag.term_iterations = raw.term_iterations;
  f.diag.converged = raw.converged;
  f.diag.fallback = raw.fallback;
  f.diag.note = raw.note;
  f.diag.flops = raw.flops;
  f.diag.singular_values = raw.singular_values * in.scale;
  f.diag.rel_error = in.energy == 0 ? 0.0 : residual(raw.surface, raw.view) / std::sqrt(in.energy);
  // ||a_in||_F = scale ||a||_F exactly: the squares scale by a power of four, the square root
  // by a power of two.
  f.diag.norm = std::sqrt(in.energy) * in.scale;
  f.diag.eckart_young_bound = opts.compute_bound ? bound() : -1.0;
  f.surface = std::move(raw.surface);
  f.view = raw.view * in.scale;
  // Last line of defence for the "never NaN" promise: a kernel bug must not flow on silently.
  if (!f.surface.allFinite() || !f.view.allFinite() || !std::isfinite(f.diag.rel_error))
    throw std::runtime_error("factorization (" + f.diag.method + ", " + f.diag.solver +
                             ") produced a non-finite value: please report this matrix");
  return f;
}

// The kernel and finish() on A already scaled (A_input = in.scale * a).
Factorization factorize_prepared(const Eigen::MatrixXd& a, ScaledInput in,
                                 const FactorOptions& opts) {
  const int k = opts.rank;
  in.energy = a.squaredNorm();
  detail::RawFactors raw;
  if (in.energy == 0) {
    raw = zero_factors(a.rows(), a.cols(), opts);
  } else {
    switch (opts.method) {
      case Method::svd: raw = detail::svd(a, k, opts, in.scale); break;
      case Method::nmf: raw = detail::nmf(a, k, opts, in.scale); break;
      case Method::power: raw = detail::power(a, k, opts, in.scale); break;
    }
  }
  in.row_nonzero.assign(static_cast<size_t>(a.rows()), 0);
  in.col_nonzero.assign(static_cast<size_t>(a.cols()), 0);
  mark_nonzero(a, 0, in);
  return finish(
      std::move(raw), opts, in,
      [&](const Eigen::MatrixXd& s, const Eigen::MatrixXd& v) {
        return residual_norm(
            a.rows(), a.cols(), [&](Eigen::Index j, Eigen::Index w) { return a.middleCols(j, w); },
            s, v);
      },
      [&] { return eckart_young_bound(a, k); });
}

// The input's checks and its power-of-two scale.
template <class Matrix>
ScaledInput scaled_input(const Matrix& a_in, const FactorOptions& opts) {
  pin_eigen_blocking();  // one summation order on every machine (ref/base/eigen_blocking.h)
  bool finite = false;
  const double max_abs = a_in.size() > 0 ? max_abs_checked(a_in, finite) : 0.0;
  if (!finite || opts.rank < 1 || a_in.size() == 0) check_input(a_in, opts.rank);  // throws
  ScaledInput in;
  in.scale = scale_for(max_abs);
  return in;
}

template <class Matrix>
Factorization factorize_scaled(const Matrix& a_in, const FactorOptions& opts) {
  const ScaledInput in = scaled_input(a_in, opts);
  // Exact: a power of two (subnormals aside); a multiply, as a division costs ten times more.
  const Eigen::MatrixXd a = a_in.template cast<double>() * (1.0 / in.scale);
  return factorize_prepared(a, in, opts);
}

// A matrix formed for the call (the product input's methods other than the fast svd): scaled
// in place, each entry the same multiply as factorize_scaled's copy.
Factorization factorize_formed(Eigen::MatrixXd& a, const FactorOptions& opts) {
  const ScaledInput in = scaled_input(a, opts);
  a *= 1.0 / in.scale;
  return factorize_prepared(a, in, opts);
}

}  // namespace

Factorization factorize(const Eigen::MatrixXd& a, const FactorOptions& opts) {
  return factorize_scaled(a, opts);
}

Factorization factorize(const Eigen::MatrixXf& a, const FactorOptions& opts) {
  return factorize_scaled(a, opts);
}

namespace {

// Column j of A = s * b into col (s.rows() entries), the blend's entries in stored order.
void product_column(const Eigen::MatrixXd& s, const Eigen::SparseMatrix<double>& b, Eigen::Index j,
                    double* col) {
  Eigen::Map<Eigen::VectorXd> out(col, s.rows());
  Eigen::SparseMatrix<double>::InnerIterator it(b, j);
  if (!it) {
    out.setZero();
    return;
  }
  out = it.value() * s.col(it.index());
  for (++it; it; ++it) out += it.value() * s.col(it.index());
}

// The residual of a product by expansion, ||A - U W^T||^2 = ||A||^2 - 2 tr(W^T A^T U) +
// tr((U^T U)(W^T W)), costs (rows x views + entries of b) x K instead of forming A again. Its
// rounding is a few ulps of ||A||^2, so it is used only where the residual^2 is at least this
// share of ||A||^2 (then good to ~1e-9 of itself); below it (a matrix of rank about K) the
// residual is formed column block by column block as for dense input. The bunny's vertex
// matrices lie far above it (svd K = 3: residual^2 / ||A||^2 is 1e-4 to 1e-2).
constexpr double kResidualExpansionFloor = 1e-6;

double product_residual_norm(const Eigen::MatrixXd& s, const Eigen::SparseMatrix<double>& b,
                             double energy, const Eigen::MatrixXd& u, const Eigen::MatrixXd& w) {
  const Eigen::MatrixXd stu = s.transpose() * u;
  const Eigen::MatrixXd atu = b.transpose() * stu;  // A^T U
  const Eigen::MatrixXd uu = u.transpose() * u, ww = w.transpose() * w;
  const double r2 = energy - 2 * w.cwiseProduct(atu).sum() + uu.cwiseProduct(ww).sum();
  if (r2 >= kResidualExpansionFloor * energy) return std::sqrt(r2);
  return residual_norm(
      s.rows(), b.cols(),
      [&](Eigen::Index j, Eigen::Index width) {
        Eigen::MatrixXd block(s.rows(), width);
        for (Eigen::Index c = 0; c < width; ++c) product_column(s, b, j + c, block.col(c).data());
        return block;
      },
      u, w);
}

// ||A||_F^2 of A = s * b (A is never whole): a column of A at a time (rows x entries of b),
// or through the Gram matrix G = s^T s, ||A||^2 = sum_j b_j^T G b_j (rows x views^2 / 2 +
// sum_j entries_j^2), which costs less when cells blend many views (view_resampling.h: an MLS
// cell blends kMlsNeighbours). The Gram path is taken only for blends of more than
// kColumnEnergyEntries entries per column on average, and only when it is cheaper: blends of
// three views (the Delaunay rule) keep the column sums, so their results are bit for bit those
// of earlier versions. The choice depends only on the shapes, so it is deterministic.
constexpr double kColumnEnergyEntries = 3;
double product_energy(const Eigen::MatrixXd& s, const Eigen::SparseMatrix<double>& b) {
  using Iterator = Eigen::SparseMatrix<double>::InnerIterator;
  const double rows = static_cast<double>(s.rows()), views = static_cast<double>(s.cols());
  double pairs = 0;
  for (Eigen::Index j = 0; j < b.outerSize(); ++j) {
    const double n = static_cast<double>(b.outerIndexPtr()[j + 1] - b.outerIndexPtr()[j]);
    pairs += n * n;
  }
  double energy = 0;
  const double entries = static_cast<double>(b.nonZeros());
  if (entries <= kColumnEnergyEntries * static_cast<double>(b.cols()) ||
      rows * entries <= rows * views * (views + 1) / 2 + pairs) {
    Eigen::VectorXd column(s.rows());
    for (Eigen::Index j = 0; j < b.cols(); ++j) {
      product_column(s, b, j, column.data());
      energy += column.squaredNorm();
    }
    return energy;
  }
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(s.cols(), s.cols());
  g.selfadjointView<Eigen::Lower>().rankUpdate(s.transpose());
  for (Eigen::Index j = 0; j < b.cols(); ++j)
    for (Iterator p(b, j); p; ++p)
      for (Iterator q(b, j); q; ++q) {
        const Eigen::Index r = std::max(p.index(), q.index()), c = std::min(p.index(), q.index());
        energy += p.value() * q.value() * g(r, c);
      }
  // Rounding can leave a tiny negative sum only for A = 0 up to rounding.
  return std::max(energy, 0.0);
}

// A = samples * blend without its zero rows and without the views that cannot contribute
// (no cell blends them, or their samples are all zero), scaled: A's nonzero rows are s * b.
// The iteration on it is the same in exact arithmetic, and the work shrinks with the rows: a
// triangle's far-edge texels have hat weight 0 (12% of a size-16 triangle's texels, 22% of a
// size-8 one's). Also fills in.row_nonzero and in.col_nonzero, A's structural zeros read off
// the factors (exactly A's zeros, unless entries of both signs cancel to an exact 0, which
// then keep their ~1e-17 in the factors).
struct KeptProduct {
  Eigen::MatrixXd s;                  // kept rows x kept views, scaled by 1 / in.scale
  Eigen::SparseMatrix<double> b;      // kept views x columns
  std::vector<Eigen::Index> rows;     // the kept rows of A, ascending
};

KeptProduct keep_nonzero(const Eigen::MatrixXd& samples, const Eigen::SparseMatrix<double>& blend,
                         ScaledInput& in) {
  using Iterator = Eigen::SparseMatrix<double>::InnerIterator;
  const int views = static_cast<int>(samples.cols()), rows = static_cast<int>(samples.rows());
  std::vector<int> slot(views, -1);  // kept view index, -1 if dropped
  std::vector<char> nonzero(views, 0), used(views, 0);
  for (int v = 0; v < views; ++v) nonzero[v] = !samples.col(v).isZero(0);
  in.col_nonzero.assign(static_cast<size_t>(blend.cols()), 0);
  for (Eigen::Index j = 0; j < blend.cols(); ++j)
    for (Iterator it(blend, j); it; ++it) {
      used[it.index()] = 1;
      in.col_nonzero[static_cast<size_t>(j)] |= nonzero[it.index()];
    }
  std::vector<int> kept_views;
  for (int v = 0; v < views; ++v)
    if (used[v] && nonzero[v]) {
      slot[v] = static_cast<int>(kept_views.size());
      kept_views.push_back(v);
    }
  in.row_nonzero.assign(static_cast<size_t>(rows), 0);
  for (int v : kept_views) {
    const double* col = samples.col(v).data();
    for (int i = 0; i < rows; ++i) in.row_nonzero[i] |= col[i] != 0;
  }
  KeptProduct kept;
  for (int i = 0; i < rows; ++i)
    if (in.row_nonzero[i]) kept.rows.push_back(i);
  const double inv = 1.0 / in.scale;
  const Eigen::Index nr = static_cast<Eigen::Index>(kept.rows.size());
  kept.s.resize(nr, static_cast<Eigen::Index>(kept_views.size()));
  for (std::size_t j = 0; j < kept_views.size(); ++j) {
    const double* src = samples.col(kept_views[j]).data();
    double* dst = kept.s.col(static_cast<Eigen::Index>(j)).data();
    for (Eigen::Index r = 0; r < nr; ++r) dst[r] = src[kept.rows[static_cast<size_t>(r)]] * inv;
  }
  // The kept entries, column by column. slot[] is increasing, so a column whose rows ascend
  // (a compressed blend's always do: setFromTriplets sorts them and sums duplicates) keeps
  // them ascending and is appended as it stands: the matrix setFromTriplets would build, entry
  // for entry, without its transposed copy and sort. Any other column order takes
  // setFromTriplets.
  bool ascending = blend.isCompressed();
  for (Eigen::Index j = 0; j < blend.cols() && ascending; ++j) {
    Eigen::Index last = -1;
    for (Iterator it(blend, j); it; ++it) {
      if (it.index() <= last) ascending = false;
      last = it.index();
    }
  }
  kept.b.resize(kept.s.cols(), blend.cols());
  if (ascending) {
    kept.b.reserve(blend.nonZeros());
    for (Eigen::Index j = 0; j < blend.cols(); ++j) {
      kept.b.startVec(j);
      for (Iterator it(blend, j); it; ++it)
        if (slot[it.index()] >= 0) kept.b.insertBack(slot[it.index()], j) = it.value();
    }
    kept.b.finalize();
    return kept;
  }
  std::vector<Eigen::Triplet<double>> w;
  w.reserve(static_cast<size_t>(blend.nonZeros()));
  for (Eigen::Index j = 0; j < blend.cols(); ++j)
    for (Iterator it(blend, j); it; ++it)
      if (slot[it.index()] >= 0) w.emplace_back(slot[it.index()], static_cast<int>(j), it.value());
  kept.b.setFromTriplets(w.begin(), w.end());
  return kept;
}

// The rows of m (A's rows) that KeptProduct kept, or m's rows put back at them (zeros between).
Eigen::MatrixXd kept_rows(const Eigen::MatrixXd& m, const KeptProduct& kept) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(kept.rows.size()), m.cols());
  for (Eigen::Index r = 0; r < out.rows(); ++r)
    out.row(r) = m.row(kept.rows[static_cast<size_t>(r)]);
  return out;
}
Eigen::MatrixXd all_rows(const Eigen::MatrixXd& m, const KeptProduct& kept, Eigen::Index rows) {
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(rows, m.cols());
  for (Eigen::Index r = 0; r < m.rows(); ++r) out.row(kept.rows[static_cast<size_t>(r)]) = m.row(r);
  return out;
}

}  // namespace

Factorization factorize(const Eigen::MatrixXd& samples, const Eigen::SparseMatrix<double>& blend,
                        const FactorOptions& opts) {
  pin_eigen_blocking();
  if (samples.cols() != blend.rows())
    throw std::invalid_argument("product input: samples have " + std::to_string(samples.cols()) +
                                " columns but the blend has " + std::to_string(blend.rows()) +
                                " rows");
  bool finite = false;
  const double max_samples = samples.size() > 0 ? max_abs_checked(samples, finite) : 0.0;
  // |A_ij| <= max|S| * ||B(:, j)||_1, so a power of two above that bound keeps A below 1.
  double max_column = 0;
  for (Eigen::Index j = 0; j < blend.outerSize(); ++j) {
    double sum = 0;
    for (Eigen::SparseMatrix<double>::InnerIterator it(blend, j); it; ++it)
      sum += std::abs(it.value());
    finite = finite && std::isfinite(sum);
    max_column = std::max(max_column, sum);
  }
  // Only the fast svd multiplies by the factors; every other method, and input the checks
  // refuse, takes the formed matrix (so the results and messages are those of dense input).
  if (opts.method != Method::svd || opts.solver != SvdSolver::fast || !finite || opts.rank < 1 ||
      samples.rows() == 0 || blend.cols() == 0) {
    // A = S B on fresh memory advised for huge pages before the product's zero-fill
    // (ref/base/huge_pages.h): the same entries, far fewer page faults.
    Eigen::MatrixXd a(samples.rows(), blend.cols());
    advise_huge_pages(a.data(), sizeof(double) * static_cast<std::size_t>(a.size()));
    a.noalias() = samples * blend;
    return factorize_formed(a, opts);
  }
  const int k = opts.rank;
  const Eigen::Index rows = samples.rows(), cols = blend.cols();
  ScaledInput in;
  // Any power of two gives the kernels the same bits (scaling by it is exact), so the bound
  // serves as well as max|A|, which would need A formed.
  in.scale = scale_for(max_samples * max_column);
  const KeptProduct kept = keep_nonzero(samples, blend, in);
  in.energy = product_energy(kept.s, kept.b);
  detail::RawFactors raw = zero_factors(rows, cols, opts);
  if (in.energy > 0) {
    // The trace, if any, sees the kept rows only.
    raw = detail::svd_fast_product(kept.s, kept.b, k, opts, in.scale);
    raw.surface = all_rows(raw.surface, kept, rows);
  }
  return finish(
      std::move(raw), opts, in,
      [&](const Eigen::MatrixXd& u, const Eigen::MatrixXd& v) {
        return product_residual_norm(kept.s, kept.b, in.energy, kept_rows(u, kept), v);
      },
      // (s has no rows at all for the zero matrix, whose bound is 0.)
      [&] {
        return in.energy == 0 ? 0.0 : eckart_young_bound(Eigen::MatrixXd(kept.s * kept.b), k);
      });
}

}  // namespace lfm::factor
