#include "ref/factorization/truncate.h"

#include "raster/parallel.h"
#include "ref/base/eigen_blocking.h"
#include "ref/resampling/decomposition.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace lfm {

namespace {

void check_full(const LightFieldFactors& full) {
  if (full.method == factor::Method::nmf)
    throw std::invalid_argument("truncate_factors: nmf factors are not nested (the best rank-k NMF is "
                                "not a truncation of a larger one): factorize nmf at each rank");
  if (full.target.active())
    throw std::invalid_argument("truncate_factors: the factors were already cut by a rank target (" +
                                to_string(full.target) + "); truncate a fixed-rank factorization");
}

void check_rank(const LightFieldFactors& full, const TruncationTable& table, int rank, const char* what) {
  check_full(full);
  if (table.rank != full.rank || table.errors.size() != full.owners.size())
    throw std::invalid_argument("truncate_factors: the truncation table was made from other factors (rank " +
                                std::to_string(table.rank) + ", " + std::to_string(table.errors.size()) +
                                " owners; the factors have rank " + std::to_string(full.rank) + ", " +
                                std::to_string(full.owners.size()) + " owners)");
  if (rank < 1 || rank > full.rank)
    throw std::invalid_argument(std::string("truncate_factors: ") + what + " " + std::to_string(rank) +
                                " is outside 1.." + std::to_string(full.rank) + " (the factors' rank)");
}

bool empty_owner(const OwnerFactors& of) { return of.surface[0].rows() == 0 || of.view[0].rows() == 0; }

// The totals FactorLightField reduces, in the same (owner, channel) order.
void reduce(const LightFieldFactors& full, LightFieldFactors& out) {
  double norm2 = 0, err2 = 0;
  for (const OwnerFactors& of : out.owners)
    for (int c = 0; c < kLightFieldChannels; ++c) {
      norm2 += of.norm[c] * of.norm[c];
      err2 += of.error[c] * of.error[c];
    }
  out.rel_error = norm2 > 0 ? std::sqrt(err2 / norm2) : 0;
  out.rel_bound = -1;  // the bound at the full rank does not apply to a truncation
  out.not_converged = full.not_converged;  // the factors are those of the full factorization
  out.fallbacks = full.fallbacks;
  out.flops = full.flops;
}

LightFieldFactors shell(const LightFieldFactors& full, int rank, const RankTarget& target) {
  LightFieldFactors out;
  out.method = full.method;
  out.rank = rank;
  out.target = target;
  out.partition = full.partition;
  out.owners.resize(full.owners.size());
  return out;
}

}  // namespace

TruncationTable truncation_table(const ResampledLightField& lf, const LightFieldFactors& full, int threads) {
  pin_eigen_blocking();  // before the threads (ref/base/eigen_blocking.h)
  check_full(full);
  const int count = matrix_count(lf);
  if (static_cast<int>(full.owners.size()) != count || full.partition != lf.partition)
    throw std::invalid_argument("truncation_table: the factors have " + std::to_string(full.owners.size()) +
                                " owners, the light field " + std::to_string(count) +
                                " (or another partition): factors of another light field");
  TruncationTable table;
  table.rank = full.rank;
  table.errors.resize(static_cast<std::size_t>(count));
  // Column by column (LightFieldColumns): the errors of the assembled matrices bit for bit,
  // without writing each owner's matrix to memory and reading it back.
  parallel_for(count, threads, [&](int owner) {
    const LightFieldColumns m(lf, owner);
    const OwnerFactors& of = full.owners[owner];
    auto& errors = table.errors[owner];
    for (int c = 0; c < kLightFieldChannels; ++c) {
      if (m.rows() == 0 || m.cols() == 0) {
        errors[c].assign(static_cast<std::size_t>(of.rank) + 1, 0.0);
        continue;
      }
      if (of.surface[c].rows() != m.rows() || of.view[c].rows() != m.cols())
        throw std::invalid_argument("truncation_table: owner " + std::to_string(owner) + "'s factors are " +
                                    std::to_string(of.surface[c].rows()) + " x " +
                                    std::to_string(of.view[c].rows()) + ", its matrix " +
                                    std::to_string(m.rows()) + " x " + std::to_string(m.cols()));
      errors[c] = truncation_errors(m, c, of.surface[c], of.view[c]);
    }
  });
  return table;
}

LightFieldFactors truncate_factors(const LightFieldFactors& full, const TruncationTable& table, int rank) {
  check_rank(full, table, rank, "rank");
  LightFieldFactors out = shell(full, rank, RankTarget{});
  for (std::size_t o = 0; o < full.owners.size(); ++o) {
    // No target: the first `rank` columns of every owner (cut_to_target, factor_light_field.h).
    const OwnerFactors& of = full.owners[o];
    cut_to_target(of, table.errors[o], RankTarget{}, rank, out.owners[o]);
    if (empty_owner(of)) out.owners[o].bound = of.bound;  // as FactorLightField leaves them
  }
  reduce(full, out);
  return out;
}

LightFieldFactors truncate_factors(const LightFieldFactors& full, const TruncationTable& table,
                                   const RankTarget& target, int max_rank) {
  check_rank(full, table, max_rank, "max rank");
  if (!target.active()) return truncate_factors(full, table, max_rank);
  LightFieldFactors out = shell(full, max_rank, target);
  // FactorLightField's cut (factor_light_field.h), on the errors of the table.
  for (std::size_t o = 0; o < full.owners.size(); ++o)
    out.capped += cut_to_target(full.owners[o], table.errors[o], target, max_rank, out.owners[o]);
  reduce(full, out);
  return out;
}

LightFieldFactors truncate_factors(const ResampledLightField& lf, const LightFieldFactors& full, int rank,
                                   int threads) {
  return truncate_factors(full, truncation_table(lf, full, threads), rank);
}

LightFieldFactors truncate_factors(const ResampledLightField& lf, const LightFieldFactors& full,
                                   const RankTarget& target, int max_rank, int threads) {
  return truncate_factors(full, truncation_table(lf, full, threads), target, max_rank);
}

LightFieldFactors compose_by_rank(const std::vector<const LightFieldFactors*>& fixed, const RankTarget& target) {
  const int K = static_cast<int>(fixed.size());
  if (K == 0 || !target.active())
    throw std::invalid_argument("compose_by_rank: needs a rank target and factorizations at ranks 1..K");
  for (int k = 1; k <= K; ++k) {
    const LightFieldFactors& f = *fixed[static_cast<std::size_t>(k - 1)];
    if (f.rank != k || f.target.active() || f.owners.size() != fixed[0]->owners.size() ||
        f.method != fixed[0]->method || f.partition != fixed[0]->partition)
      throw std::invalid_argument("compose_by_rank: entry " + std::to_string(k - 1) +
                                  " is not a fixed rank-" + std::to_string(k) +
                                  " factorization of the same light field and method");
  }
  LightFieldFactors out = shell(*fixed[0], K, target);
  for (std::size_t o = 0; o < out.owners.size(); ++o) {
    const OwnerFactors& first = fixed[0]->owners[o];
    OwnerFactors& t = out.owners[o];
    if (empty_owner(first)) {
      cut_to_target(first, {}, target, K, t);  // rank 0, as FactorLightField gives it
      continue;
    }
    const double entries = static_cast<double>(first.surface[0].rows()) * static_cast<double>(first.view[0].rows());
    if (meets_target(target, first.norm, first.norm, entries)) {
      t.rank = 0;
      t.norm = t.error = first.norm;
      for (int c = 0; c < kLightFieldChannels; ++c) {
        t.surface[c] = Eigen::MatrixXf::Zero(first.surface[c].rows(), 0);
        t.view[c] = Eigen::MatrixXf::Zero(first.view[c].rows(), 0);
        t.bound[c] = -1;
      }
      continue;
    }
    for (int k = 1; k <= K; ++k) {
      t = fixed[static_cast<std::size_t>(k - 1)]->owners[o];
      if (meets_target(target, t.error, t.norm, entries)) break;
    }
    out.capped += is_capped(target, t.rank, K, t.error, t.norm, entries);
  }
  double norm2 = 0, err2 = 0;
  for (const OwnerFactors& of : out.owners)
    for (int c = 0; c < kLightFieldChannels; ++c) {
      norm2 += of.norm[c] * of.norm[c];
      err2 += of.error[c] * of.error[c];
    }
  out.rel_error = norm2 > 0 ? std::sqrt(err2 / norm2) : 0;
  out.rel_bound = -1;
  for (const LightFieldFactors* f : fixed) {
    out.not_converged += f->not_converged;
    out.fallbacks += f->fallbacks;
    out.flops += f->flops;
  }
  return out;
}

}  // namespace lfm
