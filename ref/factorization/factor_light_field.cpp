#include "ref/factorization/factor_light_field.h"

#include "raster/parallel.h"
#include "ref/base/eigen_blocking.h"
#include "ref/base/progress.h"
#include "ref/factorization/adaptive_rank.h"

#include <cmath>
#include <stdexcept>

namespace lfm {

LightFieldFactors FactorLightField(const ResampledLightField& lf,
                                   const FactorLightFieldOptions& options) {
  return FactorLightField(lf, options, nullptr);
}

LightFieldFactors FactorLightField(const ResampledLightField& lf,
                                   const FactorLightFieldOptions& options,
                                   const OwnerChunks* chunks) {
  pin_eigen_blocking();  // before the threads: Eigen reads its cache sizes without a lock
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
  auto visit = [&](const LightFieldProduct& m) {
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
      // bundle's layout gives every owner a tile); adaptive rank gives the owner rank 0
      // (cut_to_target, which reads no errors for it).
      of.rank = K;
      for (int c = 0; c < kLightFieldChannels; ++c) {
        of.surface[c] = Eigen::MatrixXf::Zero(m.row_count(), K);
        of.view[c] = Eigen::MatrixXf::Zero(m.column_count(), K);
      }
      if (target.active()) cut_to_target(of, errors, target, K, of);
    } else if (!target.active()) {
      of.rank = K;
      factor_at(K, false);
    } else if (fo.method != factor::Method::nmf) {
      // Nested methods: one factorization at K, cut to the smallest rank that meets the
      // target (cut_to_target).
      factor_at(K, true);
      capped[m.owner] = cut_to_target(of, errors, target, K, of);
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
        capped[m.owner] = is_capped(target, of.rank, K, of.error, of.norm, entries);
      }
    }
    bar.add();
  };
  if (!chunks) {
    for_each_product(lf, options.threads, visit);
  } else {
    std::vector<char> done(count, 0);
    for (std::size_t i = 0; i < chunks->owners.size(); ++i) {
      const std::vector<int>& owners = chunks->owners[i];
      for (int o : owners)
        if (o < 0 || o >= count || done[o]++)
          throw std::invalid_argument("FactorLightField: owner " + std::to_string(o) +
                                      " is out of range or in two chunks");
      if (chunks->prepare) chunks->prepare(static_cast<int>(i));
      parallel_for(static_cast<int>(owners.size()), options.threads,
                   [&](int j) { visit(light_field_product(lf, owners[j])); });
      if (chunks->release) chunks->release(static_cast<int>(i));
    }
    for (int o = 0; o < count; ++o)
      if (!done[o]) throw std::invalid_argument("FactorLightField: owner " + std::to_string(o) + " is in no chunk");
  }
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

bool cut_to_target(const OwnerFactors& full,
                   const std::array<std::vector<double>, kLightFieldChannels>& errors,
                   const RankTarget& target, int max_rank, OwnerFactors& out) {
  // out may be full: its shape is read first, and each cut is evaluated before it is assigned.
  const Eigen::Index rows = full.surface[0].rows(), cols = full.view[0].rows();
  if (target.active() && (rows == 0 || cols == 0)) {
    out.rank = 0;
    for (int c = 0; c < kLightFieldChannels; ++c) {
      out.surface[c] = Eigen::MatrixXf::Zero(full.surface[c].rows(), 0);
      out.view[c] = Eigen::MatrixXf::Zero(full.view[c].rows(), 0);
      out.norm[c] = out.error[c] = out.bound[c] = 0;
    }
    return false;
  }
  const double entries = static_cast<double>(rows) * static_cast<double>(cols);
  std::array<double, kLightFieldChannels> norm{};
  for (int c = 0; c < kLightFieldChannels; ++c) norm[c] = errors[c][0];
  int k = max_rank;
  if (target.active()) {
    // The errors of 0 .. max_rank terms: choose_rank's K is their count less one.
    std::array<std::vector<double>, kLightFieldChannels> head;
    for (int c = 0; c < kLightFieldChannels; ++c)
      head[c].assign(errors[c].begin(), errors[c].begin() + max_rank + 1);
    k = choose_rank(target, head, norm, entries);
  }
  std::array<double, kLightFieldChannels> at_k{};
  for (int c = 0; c < kLightFieldChannels; ++c) at_k[c] = errors[c][static_cast<std::size_t>(k)];
  out.rank = k;
  out.norm = full.norm;
  for (int c = 0; c < kLightFieldChannels; ++c) {
    out.surface[c] = full.surface[c].leftCols(k).eval();
    out.view[c] = full.view[c].leftCols(k).eval();
    out.error[c] = at_k[c];
    out.bound[c] = -1;
  }
  return is_capped(target, k, max_rank, at_k, norm, entries);
}

}  // namespace lfm
