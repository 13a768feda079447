#include "ref/factorization/factor_light_field.h"

#include "ref/base/progress.h"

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
  std::vector<int> not_converged(count, 0), fallbacks(count, 0);
  std::vector<double> flops(count, 0);
  factor::FactorOptions fo = options.factor;
  fo.trace = nullptr;
  Progress bar("factor", count, "matrices", options.progress);
  // Factored form: the fast svd multiplies by the samples and the blend, never forming F.
  for_each_product(lf, options.threads, [&](const LightFieldProduct& m) {
    OwnerFactors& of = out.owners[m.owner];
    const int K = fo.rank;
    of.rank = K;
    for (int c = 0; c < kLightFieldChannels; ++c) {
      if (m.row_count() == 0 || m.column_count() == 0) {
        of.surface[c] = Eigen::MatrixXf::Zero(m.row_count(), K);
        of.view[c] = Eigen::MatrixXf::Zero(m.column_count(), K);
        continue;
      }
      const factor::Factorization f = factor::factorize(m.samples[c], m.blend, fo);
      of.surface[c] = f.surface.cast<float>();
      of.view[c] = f.view.cast<float>();
      of.norm[c] = f.diag.norm;
      of.error[c] = f.diag.rel_error * of.norm[c];
      of.bound[c] = f.diag.eckart_young_bound < 0 ? -1 : f.diag.eckart_young_bound * of.norm[c];
      if (!f.diag.converged) ++not_converged[m.owner];
      if (!f.diag.fallback.empty()) ++fallbacks[m.owner];
      flops[m.owner] += f.diag.flops;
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
    out.flops += flops[o];
  }
  out.rel_error = norm2 > 0 ? std::sqrt(err2 / norm2) : 0;
  out.rel_bound = have_bound ? (norm2 > 0 ? std::sqrt(bound2 / norm2) : 0) : -1;
  return out;
}

}  // namespace lfm
