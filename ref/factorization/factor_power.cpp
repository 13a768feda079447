// Rank-1 power iteration with deflation, one term at a time: the method of the LFM paper's
// appendix (Chen et al. 2002). For term t: v <- R^T R v / ||R^T R v|| on the residual
// R = A - sum_{s<t} u_s sigma_s v_s^T, until v stops changing; then R -= u sigma v^T.
// It converges at the rate (sigma_{t+1} / sigma_t)^2 per iteration, so where two singular
// values are (nearly) equal it does not converge within max_iter: it says so (diag.converged
// false, diag.note) instead of pretending, and keeps the last iterate.
//
// Acceleration (same fixed point, same stopping rule): a term that has not converged after
// kPowerGramAfter iterations forms the Gram matrix G = R^T R of the smaller side (columns;
// n^2 m flops once, about n / 4 iterations' worth) and iterates v <- G v / ||G v|| there, at
// n^2 per step instead of 2 m n; later terms start from G too, which is deflated along with R
// (G' = G - sigma (v h^T + h v^T) + sigma^2 v v^T with h = R^T u). The iteration on R then
// resumes from that v, so every term still ends with iterations on R itself meeting the
// tolerance: G only supplies the start. G squares the condition number (FACTS.md), so its
// iterate may stall at rounding level; it stops after max_iter steps and R's iterations carry
// on as before. Matrices with more columns than rows are not accelerated.
#include "ref/factorization/factor_power.h"

#include "ref/base/huge_pages.h"

#include <cmath>
#include <cstdio>
#include <string>

namespace lfm::factor::detail {

namespace {
constexpr double kExhaustedPerTol = 10;
// Iterations on R after which a term forms the Gram matrix: a term this slow has
// sigma_{t+1} / sigma_t above about 0.5, and forming G costs about n / 4 more.
constexpr int kPowerGramAfter = 16;

// v <- G v / ||G v|| until it moves by at most tol or max_iter steps; v stays unit.
void gram_iterate(const Eigen::MatrixXd& gram, Eigen::VectorXd& v, double tol, int max_iter) {
  Eigen::VectorXd w(v.size());
  for (int it = 0; it < max_iter; ++it) {
    w.noalias() = gram * v;
    const double wn = w.norm();
    if (!(wn > 0)) return;  // v in G's null space: R's own iteration decides the term
    w /= wn;
    const double change = (w - v).norm();
    v = w;
    if (change <= tol) return;
  }
}

void trace_power(const FactorOptions& opts, TraceStep::Kind kind, int term, int iteration,
                 double rayleigh, double change, const Eigen::VectorXd& v, double rel_error) {
  if (!opts.trace) return;
  TraceStep step;
  step.kind = kind;
  step.term = term;
  step.iteration = iteration;
  step.rayleigh = rayleigh;
  step.change = change;
  step.vector = v;
  step.rel_error = rel_error;
  opts.trace(step);
}
}  // namespace

RawFactors power(const Eigen::MatrixXd& a, int k, const FactorOptions& opts, double scale) {
  const Eigen::Index m = a.rows(), n = a.cols();
  const int max_iter = opts.max_iter > 0 ? opts.max_iter : kDefaultMaxIterPower;
  const double tol = opts.tol > 0 ? opts.tol : kDefaultTolPower;
  const double a_energy = a.squaredNorm();
  RawFactors out;
  out.surface = Eigen::MatrixXd::Zero(m, k);
  out.view = Eigen::MatrixXd::Zero(n, k);
  out.singular_values = Eigen::VectorXd::Zero(k);
  out.term_iterations.assign(static_cast<size_t>(k), 0);
  out.converged = true;
  // The residual, a fresh copy of A: on huge pages (ref/base/huge_pages.h), the same entries.
  Eigen::MatrixXd r(m, n);
  advise_huge_pages(r.data(), sizeof(double) * static_cast<std::size_t>(r.size()));
  r = a;
  Eigen::MatrixXd gram;  // R^T R once a term was slow (empty before; see the header comment)
  Rng rng(opts.seed);
  const double step_flops = 4.0 * static_cast<double>(m) * static_cast<double>(n);
  const double dm = static_cast<double>(m), dn = static_cast<double>(n);
  for (int t = 0; t < k; ++t) {
    // An exhausted residual (K > rank) leaves the remaining terms empty. Each deflation leaves
    // errors of about tol * sigma_t behind (the vector is known to tol), so a residual below
    // kExhaustedPerTol * tol * ||A|| is that debris, not a term: stop, converged.
    if (r.norm() <= kExhaustedPerTol * tol * std::sqrt(a_energy)) break;
    Eigen::VectorXd v = rng.normal_matrix(n, 1).col(0);
    v.normalize();  // a Gaussian vector is nonzero with probability 1; norm > 0 here
    if (gram.size() > 0) gram_iterate(gram, v, tol, max_iter);
    Eigen::VectorXd u(m), w(n);
    double sigma = 0, change = 0;
    bool term_converged = false;
    int it = 0;
    while (it < max_iter) {
      if (it == kPowerGramAfter && gram.size() == 0 && n <= m) {
        gram = Eigen::MatrixXd::Zero(n, n);
        gram.selfadjointView<Eigen::Lower>().rankUpdate(r.transpose());
        gram.triangularView<Eigen::StrictlyUpper>() = gram.transpose();
        out.flops += dm * dn * dn;
        gram_iterate(gram, v, tol, max_iter);
      }
      ++it;
      u.noalias() = r * v;
      sigma = u.norm();  // the Rayleigh quotient u^T R v for the unit u = Rv/||Rv||
      if (!(sigma > 0)) break;  // v fell into R's null space: the term is empty
      u /= sigma;
      w.noalias() = r.transpose() * u;
      const double wn = w.norm();
      if (!(wn > 0)) break;
      w /= wn;
      change = (w - v).norm();
      v = w;
      out.flops += step_flops;
      trace_power(opts, TraceStep::Kind::power_step, t, it, sigma * scale, change, v, 0);
      if (change <= tol) {
        term_converged = true;
        break;
      }
    }
    u.noalias() = r * v;
    sigma = u.norm();
    out.flops += 2.0 * static_cast<double>(m) * static_cast<double>(n);
    out.term_iterations[t] = it;
    out.iterations += it;
    if (!(sigma > 0)) break;
    u /= sigma;
    if (!term_converged) {
      out.converged = false;
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    "term %d did not converge in %d iterations (last change %.3g > tol %.3g): "
                    "sigma_%d is not separated from sigma_%d",
                    t + 1, it, change, tol, t + 1, t + 2);
      out.note += (out.note.empty() ? "" : "; ") + std::string(buf);
    }
    out.surface.col(t) = u;
    out.view.col(t) = sigma * v;
    out.singular_values(t) = sigma;
    if (gram.size() > 0) {  // G' = (R - u sigma v^T)^T (R - u sigma v^T), u unit
      const Eigen::VectorXd h = r.transpose() * u;
      gram.noalias() -= sigma * (v * h.transpose() + h * v.transpose());
      gram.noalias() += (sigma * sigma) * (v * v.transpose());
      out.flops += 2 * dm * dn + 6 * dn * dn;
    }
    r.noalias() -= u * (sigma * v).transpose();
    if (opts.trace)
      trace_power(opts, TraceStep::Kind::power_term, t, it, sigma * scale, change, v,
                  std::sqrt(r.squaredNorm() / a_energy));
  }
  if (k > std::min(m, n))
    out.fallback = "K > min(rows, cols): terms beyond " + std::to_string(std::min(m, n)) +
                   " are zero";
  return out;
}

}  // namespace lfm::factor::detail
