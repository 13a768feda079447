// Non-negative matrix factorization A ~ W H^T, W >= 0 (rows x K), H >= 0 (cols x K).
//  - Start: NNDSVD (Boutsidis & Gallopoulos 2008, "SVD based initialization: A head start for
//    nonnegative matrix factorization", algorithm 1), or uniform random (scikit-learn's
//    scale sqrt(mean(A) / K)). A term NNDSVD leaves entirely zero (K above the rank) is
//    re-seeded with random values so HALS can still use it: K = 4 on a matrix of rank 3 and
//    non-negative rank 4 then finds the exact factorization.
//  - HALS (default): exact coordinate descent on one column of W, then of H, at a time
//    (Cichocki & Phan 2009; Gillis 2014, "The why and how of nonnegative matrix
//    factorization", section 3.1.2): w_k <- max(0, w_k + ((A H)_k - W (H^T H)_k) / (H^T H)_kk),
//    with several sweeps per product (accelerated HALS, see hals_sweeps).
//  - MU: Lee & Seung 2001 multiplicative updates W <- W .* (A H) ./ (W H^T H + eps). Taught
//    first, and they fail instructively: a zero entry never changes again ("locking"), and
//    convergence is slow. Without the eps they give NaN on a zero row and column (FACTS.md).
// Stopping criterion: the residual e_t = ||A - W H^T||_F falls below kExactNmf ||A||_F
// (exact), or one sweep lowers it by no more than tol * e_t, or max_iter sweeps.
#include "ref/factorization/factor_nmf.h"

#include "ref/factorization/factor_svd.h"
#include "ref/factorization/packed_product.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace lfm::factor::detail {

namespace {

// A column whose squared norm is below this (A scaled to max |a| in [0.5, 1)) is dead: the
// coordinate update would divide by it. Far below any column a real term can have.
constexpr double kDeadColumn = 1e-200;
// MU's denominator guard. Numerators are at most ||A||_F^2 <= rows * cols after scaling, so
// numerator / eps cannot overflow, and a zero factor entry times it stays exactly 0.
constexpr double kMuEpsilon = 1e-12;
// Relative residual taken as exact (then we stop): below what integers printed to 1e-9 need.
constexpr double kExactNmf = 1e-13;
// The cheap residual ||A||^2 - 2 tr(W^T A H) + tr(W^T W H^T H) cancels catastrophically below
// this relative size (its rounding is ~eps ||A||^2): compute the residual directly there.
constexpr double kCheapResidualFloor = 1e-12;
// The NNDSVD start's fast-svd tolerance (factor_svd.h): a start needs the leading singular
// vectors roughly, not to the 1e-10 of factor_options.h (HALS moves away from them at once);
// 1e-4 saves one to two power steps per matrix.
constexpr double kNndsvdStartTol = 1e-4;

// Accelerated HALS (Gillis & Glineur 2012, "Accelerated multiplicative updates and
// hierarchical ALS algorithms for nonnegative matrix factorization", section 3): the products
// A H and H^T H cost O(m n K), one coordinate sweep over W only O(m K^2), so several sweeps
// reuse one product. Each sweep is an exact block minimization, so the error never rises.
// Sweeps stop when one changes W by less than kHalsInnerDelta of what the first changed.
constexpr int kHalsInnerMax = 10;
constexpr double kHalsInnerDelta = 0.1;  // Gillis & Glineur's delta

// Coordinate sweeps on x (W or H) for the problem min ||A - x y^T|| with `axy` = A y (or
// A^T x) and `gram` = y^T y held fixed: x_k <- max(0, x_k + (axy_k - x gram_k) / gram_kk).
void hals_sweeps(Eigen::MatrixXd& x, const Eigen::MatrixXd& axy, const Eigen::MatrixXd& gram) {
  const Eigen::Index k = x.cols();
  double first = 0;
  Eigen::VectorXd col(x.rows());
  for (int sweep = 0; sweep < kHalsInnerMax; ++sweep) {
    double moved = 0;
    for (Eigen::Index t = 0; t < k; ++t) {
      const double d = gram(t, t);
      if (!(d > kDeadColumn)) continue;  // guarded division: a dead term stays dead
      col = (x.col(t) + (axy.col(t) - x * gram.col(t)) / d).cwiseMax(0.0);
      moved += (col - x.col(t)).squaredNorm();
      x.col(t) = col;
    }
    if (sweep == 0) first = moved;
    if (!(moved > kHalsInnerDelta * kHalsInnerDelta * first)) break;
  }
}

double residual2_direct(const Eigen::MatrixXd& a, const Eigen::MatrixXd& w,
                        const Eigen::MatrixXd& h) {
  return (a - w * h.transpose()).squaredNorm();
}

void nndsvd_start(const Eigen::MatrixXd& a, int k, const FactorOptions& opts, double scale,
                  Eigen::MatrixXd& w, Eigen::MatrixXd& h, RawFactors& out) {
  FactorOptions svd_opts = opts;
  svd_opts.trace = nullptr;
  svd_opts.max_iter = 0;
  svd_opts.tol = kNndsvdStartTol;
  const int r = static_cast<int>(std::min<Eigen::Index>(k, std::min(a.rows(), a.cols())));
  RawFactors s = svd(a, r, svd_opts, scale);
  out.flops += s.flops;
  out.singular_values = s.singular_values;
  if (!s.fallback.empty()) out.fallback = "nndsvd start: " + s.fallback;
  for (int t = 0; t < r; ++t) {
    const double sigma = s.view.col(t).norm();
    if (!(sigma > 0)) continue;
    const Eigen::VectorXd x = s.surface.col(t);
    const Eigen::VectorXd y = s.view.col(t) / sigma;
    const Eigen::VectorXd xp = x.cwiseMax(0.0), xn = (-x).cwiseMax(0.0);
    const Eigen::VectorXd yp = y.cwiseMax(0.0), yn = (-y).cwiseMax(0.0);
    const double xpn = xp.norm(), xnn = xn.norm(), ypn = yp.norm(), ynn = yn.norm();
    const double mp = xpn * ypn, mn = xnn * ynn;
    // The dominant sign pattern of the rank-1 term sigma x y^T (Boutsidis & Gallopoulos, alg. 1);
    // the first term is non-negative up to sign for a non-negative A (Perron-Frobenius).
    if (mp >= mn && mp > 0) {
      const double c = std::sqrt(sigma * mp);
      w.col(t) = c * xp / xpn;
      h.col(t) = c * yp / ypn;
    } else if (mn > 0) {
      const double c = std::sqrt(sigma * mn);
      w.col(t) = c * xn / xnn;
      h.col(t) = c * yn / ynn;
    }
  }
}

// scikit-learn's random-init scale: W H^T then has the mean of A.
double random_scale(const Eigen::MatrixXd& a, int k) {
  return std::sqrt(a.cwiseAbs().mean() / k);
}

void trace_nmf(const FactorOptions& opts, TraceStep::Kind kind, int it,
               const Eigen::MatrixXd& w, const Eigen::MatrixXd& h, double rel_error,
               double change, double scale) {
  if (!opts.trace) return;
  TraceStep step;
  step.kind = kind;
  step.iteration = it;
  step.surface = w;
  step.view = h * scale;
  step.rel_error = rel_error;
  step.change = change;
  opts.trace(step);
}

}  // namespace

RawFactors nmf(const Eigen::MatrixXd& a, int k, const FactorOptions& opts, double scale) {
  const Eigen::Index m = a.rows(), n = a.cols();
  const int max_iter = opts.max_iter > 0 ? opts.max_iter : kDefaultMaxIterNmf;
  const double tol = opts.tol > 0 ? opts.tol : kDefaultTolNmf;
  const double a_norm2 = a.squaredNorm();
  const double a_norm = std::sqrt(a_norm2);
  const double dm = static_cast<double>(m), dn = static_cast<double>(n), dk = k;
  RawFactors out;
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(m, k), h = Eigen::MatrixXd::Zero(n, k);
  Rng rng(opts.seed);
  const double rs = random_scale(a, k);
  if (opts.nmf_init == NmfInit::nndsvd) {
    nndsvd_start(a, k, opts, scale, w, h, out);
    int reseeded = 0;
    for (int t = 0; t < k; ++t)
      if (w.col(t).squaredNorm() <= kDeadColumn || h.col(t).squaredNorm() <= kDeadColumn) {
        for (Eigen::Index i = 0; i < m; ++i) w(i, t) = rs * rng.uniform();
        for (Eigen::Index j = 0; j < n; ++j) h(j, t) = rs * rng.uniform();
        ++reseeded;
      }
    if (reseeded > 0)
      out.fallback += (out.fallback.empty() ? "" : "; ") + std::to_string(reseeded) +
                      " empty NNDSVD term(s) re-seeded at random";
  } else {
    for (int t = 0; t < k; ++t) {
      for (Eigen::Index i = 0; i < m; ++i) w(i, t) = rs * rng.uniform();
      for (Eigen::Index j = 0; j < n; ++j) h(j, t) = rs * rng.uniform();
    }
  }
  if (a.minCoeff() < 0 && opts.nmf_algo == NmfAlgo::mu)
    out.note = "input has negative entries: MU numerators clamped at 0 (projected MU)";

  double err = std::sqrt(residual2_direct(a, w, h));
  trace_nmf(opts, TraceStep::Kind::nmf_init, 0, w, h, err / a_norm, 0, scale);
  Eigen::MatrixXd ah(m, k), ata_w(n, k), hth(k, k), wtw(k, k);
  // A and Aᵀ packed once for every sweep's A H and Aᵀ W: Eigen's products, bit for bit
  // (packed_product.h).
  const PackedLeftFactor a_lhs(a, false, k), at_lhs(a, true, k);
  hth.noalias() = h.transpose() * h;
  out.converged = false;
  int it = 0;
  if (err <= kExactNmf * a_norm) out.converged = true;
  while (!out.converged && it < max_iter) {
    ++it;
    a_lhs.multiply(h, ah);
    if (opts.nmf_algo == NmfAlgo::hals) {
      hals_sweeps(w, ah, hth);
    } else {
      const Eigen::MatrixXd num = ah.cwiseMax(0.0);
      const Eigen::MatrixXd den = (w * hth).array() + kMuEpsilon;
      w = w.cwiseProduct(num.cwiseQuotient(den));
    }
    at_lhs.multiply(w, ata_w);
    wtw.noalias() = w.transpose() * w;
    if (opts.nmf_algo == NmfAlgo::hals) {
      hals_sweeps(h, ata_w, wtw);
    } else {
      const Eigen::MatrixXd num = ata_w.cwiseMax(0.0);
      const Eigen::MatrixXd den = (h * wtw).array() + kMuEpsilon;
      h = h.cwiseProduct(num.cwiseQuotient(den));
    }
    hth.noalias() = h.transpose() * h;
    out.flops += 4 * dm * dn * dk + 2 * (dm + dn) * dk * dk * (kHalsInnerMax + 1);
    double e2 = a_norm2 - 2 * ata_w.cwiseProduct(h).sum() + wtw.cwiseProduct(hth).sum();
    if (e2 < kCheapResidualFloor * a_norm2) {
      e2 = residual2_direct(a, w, h);
      out.flops += 2 * dm * dn * dk;
    }
    const double e = std::sqrt(std::max(e2, 0.0));
    const double decrease = err - e;
    err = e;
    trace_nmf(opts, TraceStep::Kind::nmf_step, it, w, h, e / a_norm,
              e > 0 ? decrease / e : 0.0, scale);
    if (e <= kExactNmf * a_norm || decrease <= tol * e) out.converged = true;
  }
  out.iterations = it;
  if (!out.converged)
    out.note += (out.note.empty() ? "" : "; ") + std::string("stopped at max_iter = ") +
                std::to_string(max_iter) + " before the residual settled";
  out.surface = std::move(w);
  out.view = std::move(h);
  return out;
}

}  // namespace lfm::factor::detail
