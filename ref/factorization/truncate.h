// Lower-rank factors from a factorization at a larger rank, for the nested methods (svd and
// power; adaptive_rank.h says why they are nested and nmf is not): every owner keeps the first
// k columns of its surface and view factors, and the error of those k terms is computed
// exactly from the owner's matrix (truncation_errors). The cut itself, the choice of k under a
// target included, is cut_to_target (factor_light_field.h), the one FactorLightField's
// adaptive path makes; it lives there because FactorLightField calls it and this header
// includes that one (no include cycle).
//
// `lfm sweep` uses it to serve every rank K' <= K of one (method, view resolution, size set)
// from one factorization at K: a truncated rank-K' row equals a rank-K' run to within the
// solver's tolerance (for power the first K' terms are the same computation; for the fast svd
// a larger block only captures the top K' directions better), and an adaptive row whose most
// terms per owner is K is bit for bit the adaptive run (which factorizes at K and makes the
// same cut).
//
// nmf is not nested, but its adaptive path (FactorLightField) factorizes each owner at
// k = 1, 2, ... and keeps the first k that meets the target: those are the owner's fixed rank-k
// factorizations (the same options and seed). compose_by_rank builds that result from fixed
// factorizations at every rank 1 .. K already made, instead of factorizing again.
//
// Does not: truncate nmf factors (refused), re-truncate factors that a target already cut
// (refused), keep Eckart-Young bounds (the bound at K does not apply to K' < K: bound -1).
#pragma once

#include "ref/factorization/adaptive_rank.h"
#include "ref/factorization/factor_light_field.h"
#include "ref/resampling/resampling.h"

#include <array>
#include <vector>

namespace lfm {

// The exact errors of every truncation of a factorization: errors[o][c][k] =
// ||F_o^c - sum_{i<k} surface_i view_i^T||_F for k = 0 .. owners[o].rank (k = 0: the norm).
struct TruncationTable {
  int rank = 0;  // LightFieldFactors::rank of the factors it was made from
  std::vector<std::array<std::vector<double>, kLightFieldChannels>> errors;  // owner order
};

// One pass over the matrices (for_each_matrix, `threads` at a time). Throws
// std::invalid_argument when `full` is not a fixed-rank svd or power factorization of `lf`.
TruncationTable truncation_table(const ResampledLightField& lf, const LightFieldFactors& full,
                                 int threads = 1);

// Every owner at rank `rank` (1 .. full.rank): the fixed-rank factors of that rank.
LightFieldFactors truncate_factors(const LightFieldFactors& full, const TruncationTable& table,
                                   int rank);
// Every owner at the smallest rank in [0, max_rank] that meets `target` (cut_to_target), max_rank
// in 1 .. full.rank: FactorLightField's adaptive result with factor.rank = max_rank.
LightFieldFactors truncate_factors(const LightFieldFactors& full, const TruncationTable& table,
                                   const RankTarget& target, int max_rank);

// The same, the table made here (one pass over the matrices).
LightFieldFactors truncate_factors(const ResampledLightField& lf, const LightFieldFactors& full,
                                   int rank, int threads = 1);
LightFieldFactors truncate_factors(const ResampledLightField& lf, const LightFieldFactors& full,
                                   const RankTarget& target, int max_rank, int threads = 1);

// FactorLightField's adaptive result for `target` with factor.rank = K from fixed-rank
// factorizations of one light field at ranks 1 .. K (fixed[k - 1] at rank k, any method; meant
// for nmf): owner o gets rank 0 when its norm meets the target, else the factors of the first
// k whose errors meet it (K when none does). Equal to the adaptive run except for rounding in
// the rank-0 test (the factorization's norm, not the matrix's) and the counts: not_converged,
// fallbacks and flops are the sums over the K factorizations (the adaptive run counts only the
// ranks each owner tried). Throws std::invalid_argument when the ranks are not 1 .. K or the
// factorizations disagree on their owners.
LightFieldFactors compose_by_rank(const std::vector<const LightFieldFactors*>& fixed, const RankTarget& target);

}  // namespace lfm
