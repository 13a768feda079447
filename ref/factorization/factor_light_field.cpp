#include "ref/factorization/factor_light_field.h"

#include "ref/base/progress.h"
#include "ref/factorization/adaptive_rank.h"

#include <cmath>
#include <stdexcept>

namespace lfm {

LightFieldFactors FactorLightField(const ResampledLightField& lf,
                                   const FactorLightFieldOptions& options) {
  if (options.factor.rank < 1)
    throw std::invalid_argument("factorization rank must be at least 1 (got " +
                                std::to_string(options.factor.rank) + ")");
  LightFieldFactors out;
  out.method = options.factor.method;
  out.rank = options.factor.rank;
  out.target = options.target;
  out.partition = lf.partition;
  const int count = matrix_count(lf);
  out.owners.resize(count);
  std::vector<int> not_converged(count, 0), fallbacks(count, 0), capped(count, 0);
  std::vector<double> flops(count, 0);
  factor::FactorOptions fo = options.factor;
  fo.trace = nullptr;
  Progress bar("factor", count, "matrices", options.progress);
  const RankTarget& target = options.target;
  // Factored form (decomposition.h): the fast svd multiplies by the samples and the blend and
  // never forms F; the adaptive rank's exact truncation errors take the assembled matrix.
  for_each_product(lf, options.threads, [&](const LightFieldProduct& m) {
    const LightFieldMatrix dense =
        target.active() ? light_field_matrix(lf, m.owner) : LightFieldMatrix{};
    OwnerFactors& of = out.owners[m.owner];
    const int K = fo.rank;
    // One factorization of every channel at rank k; the errors of its first 0..k terms.
    std::array<std::vector<double>, kLightFieldChannels> errors;
    auto factor_at = [&](int k, bool truncations) {
      factor::FactorOptions at_k = fo;  // fo is shared by the threads: never written here
      at_k.rank = k;
      for (int c = 0; c < kLightFieldChannels; ++c) {
        const factor::Factorization f = factor::factorize(m.samples[c], m.blend, at_k);
        of.surface[c] = f.surface.cast<float>();
        of.view[c] = f.view.cast<float>();
        of.norm[c] = f.diag.norm;
        of.error[c] = f.diag.rel_error * of.norm[c];
        of.bound[c] = f.diag.eckart_young_bound < 0 ? -1 : f.diag.eckart_young_bound * of.norm[c];
        if (!f.diag.converged) ++not_converged[m.owner];
        if (!f.diag.fallback.empty()) ++fallbacks[m.owner];
        flops[m.owner] += f.diag.flops;
        if (truncations) errors[c] = truncation_errors(dense.channel[c], of.surface[c], of.view[c]);
      }
    };
    const double entries = static_cast<double>(m.row_count()) * static_cast<double>(m.column_count());
    if (m.row_count() == 0 || m.column_count() == 0) {
      // No views (or no texels): nothing to factorize. Fixed rank keeps K zero terms (the
      // bundle's layout gives every owner a tile); adaptive rank gives the owner rank 0.
      of.rank = target.active() ? 0 : K;
      for (int c = 0; c < kLightFieldChannels; ++c) {
        of.surface[c] = Eigen::MatrixXf::Zero(m.row_count(), of.rank);
        of.view[c] = Eigen::MatrixXf::Zero(m.column_count(), of.rank);
      }
    } else if (!target.active()) {
      of.rank = K;
      factor_at(K, false);
    } else if (fo.method != factor::Method::nmf) {
      // Nested methods: one factorization at K, truncated to the smallest rank that meets
      // the target (adaptive_rank.h).
      factor_at(K, true);
      std::array<double, kLightFieldChannels> norm{};
      for (int c = 0; c < kLightFieldChannels; ++c) norm[c] = errors[c][0];
      of.rank = choose_rank(target, errors, norm, entries);
      std::array<double, kLightFieldChannels> at_cap{};
      for (int c = 0; c < kLightFieldChannels; ++c) at_cap[c] = errors[c][static_cast<std::size_t>(K)];
      capped[m.owner] = of.rank == K && !meets_target(target, at_cap, norm, entries);
      for (int c = 0; c < kLightFieldChannels; ++c) {
        of.surface[c] = of.surface[c].leftCols(of.rank).eval();
        of.view[c] = of.view[c].leftCols(of.rank).eval();
        of.error[c] = errors[c][static_cast<std::size_t>(of.rank)];
        of.bound[c] = -1;  // the bound at K does not apply to the truncation
      }
    } else {
      // NMF is not nested: factorized at k = 1, 2, ... until the target is met (or k = K).
      std::array<double, kLightFieldChannels> norm{};
      for (int c = 0; c < kLightFieldChannels; ++c)
        norm[c] = static_cast<double>(dense.channel[c].cast<double>().norm());
      of.rank = 0;
      if (meets_target(target, norm, norm, entries)) {
        for (int c = 0; c < kLightFieldChannels; ++c) {
          of.surface[c] = Eigen::MatrixXf::Zero(m.row_count(), 0);
          of.view[c] = Eigen::MatrixXf::Zero(m.column_count(), 0);
          of.norm[c] = of.error[c] = norm[c];
          of.bound[c] = -1;
        }
      } else {
        for (int k = 1; k <= K; ++k) {
          factor_at(k, false);
          of.rank = k;
          if (meets_target(target, of.error, of.norm, entries)) break;
        }
        capped[m.owner] = of.rank == K && !meets_target(target, of.error, of.norm, entries);
      }
    }
    bar.add();
  });
  // Ordered reductions (owner order), so the totals do not depend on the thread count.
  double norm2 = 0, err2 = 0, bound2 = 0;
  bool have_bound = fo.compute_bound;
  for (int o = 0; o < count; ++o) {
    for (int c = 0; c < kLightFieldChannels; ++c) {
      norm2 += out.owners[o].norm[c] * out.owners[o].norm[c];
      err2 += out.owners[o].error[c] * out.owners[o].error[c];
      if (out.owners[o].bound[c] < 0 && out.owners[o].norm[c] > 0) have_bound = false;
      bound2 += out.owners[o].bound[c] > 0 ? out.owners[o].bound[c] * out.owners[o].bound[c] : 0;
    }
    out.not_converged += not_converged[o];
    out.fallbacks += fallbacks[o];
    out.capped += capped[o];
    out.flops += flops[o];
  }
  out.rel_error = norm2 > 0 ? std::sqrt(err2 / norm2) : 0;
  out.rel_bound = have_bound ? (norm2 > 0 ? std::sqrt(bound2 / norm2) : 0) : -1;
  return out;
}

}  // namespace lfm
