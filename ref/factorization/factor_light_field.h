// Stage CalcDecomp, second half: every light-field matrix of a ResampledLightField
// (decomposition.h) factorized by one method (factorization.h), channel by channel.
//
// For owner o (a vertex, or a triangle when triangle-centred) and colour channel c, the matrix
// F_o^c (rows: texels of o's ring, columns: used view-map cells) is approximated by
//   F_o^c ~ sum_k surface_o^c(:, k) * view_o^c(:, k)^T,      k = 0 .. K-1
// with the factorization's own normalization (unit surface columns, terms by energy, the sign
// rule). Each channel is factorized on its own: the three channels of term k are unrelated
// factorizations that a renderer evaluates together because texture products are per channel
// (ARB_texture_env_combine MODULATE multiplies R by R, G by G, B by B).
//
// Matrices are assembled one at a time per thread (for_each_matrix) and dropped once
// factorized; only the factors are kept (rows x K + columns x K floats per channel).
// Deterministic: each owner is factorized by itself with the method's fixed seed; results are
// stored by owner index, so the output does not depend on the thread count.
//
// With a rank target each owner gets its own rank (the rule: adaptive_rank.h). svd and power
// are factorized at K and cut by cut_to_target below, the one cut truncate_factors
// (truncate.h) also makes; nmf is factorized at k = 1, 2, ... until the target is met.
#pragma once

#include "ref/factorization/adaptive_rank.h"
#include "ref/factorization/factorization.h"
#include "ref/resampling/decomposition.h"
#include "ref/resampling/resampling.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

namespace lfm {

struct OwnerFactors {
  // The owner's rank k_o (<= LightFieldFactors::rank): surface and view have k_o columns.
  int rank = 0;
  // Per channel: surface (rows x K) and view (used cells x K), as floats (the light field's
  // own precision; the factorization ran in double).
  std::array<Eigen::MatrixXf, kLightFieldChannels> surface, view;
  std::array<double, kLightFieldChannels> norm{0, 0, 0};   // ||F_o^c||_F
  std::array<double, kLightFieldChannels> error{0, 0, 0};  // ||F_o^c - surface view^T||_F
  std::array<double, kLightFieldChannels> bound{0, 0, 0};  // Eckart-Young error (-1: not computed)
};

struct LightFieldFactors {
  factor::Method method = factor::Method::svd;
  int rank = 0;                      // K: the most any owner has
  RankTarget target;                 // how the owners' ranks were chosen
  Partition partition = Partition::vertex_centred;
  std::vector<OwnerFactors> owners;  // matrix_count(lf) entries, owner order
  // Over every owner and channel: sqrt(sum error^2 / sum norm^2).
  double rel_error = 0;
  double rel_bound = -1;             // the same with the Eckart-Young errors (-1: not computed)
  int not_converged = 0;             // (owner, channel) factorizations that did not converge
  int fallbacks = 0;                 // ... that took a fallback (dense SVD for tiny matrices)
  int capped = 0;                    // adaptive: owners at rank K that do not meet the target
  double flops = 0;
};

struct FactorLightFieldOptions {
  factor::FactorOptions factor;  // method, rank (the most per owner), solver, ...; trace is ignored
  RankTarget target;             // none: every owner gets factor.rank
  int threads = 1;
  bool progress = false;  // base/progress.h display on stderr (a terminal only)
};

// Throws std::invalid_argument for a bad rank; owners without views (no columns) get empty
// factors.
LightFieldFactors FactorLightField(const ResampledLightField& lf,
                                   const FactorLightFieldOptions& options);

// The same factors, bit for bit, with the owners taken in chunks, so that the light field
// need hold the samples of one chunk's owners only (the pipeline's streaming,
// ref/pipeline/pipeline.h): prepare(i) runs before chunk i's owners are factorized (it fills
// the textures they read: resampling.h ResampleTextures), release(i) after them (it frees what
// no later chunk reads). Each owner is factorized by itself and the totals are reduced in owner
// order, so neither the chunks nor the thread count change a bit. Every owner must be in
// exactly one chunk (std::invalid_argument otherwise).
struct OwnerChunks {
  std::vector<std::vector<int>> owners;
  std::function<void(int chunk)> prepare, release;
};
LightFieldFactors FactorLightField(const ResampledLightField& lf,
                                   const FactorLightFieldOptions& options,
                                   const OwnerChunks* chunks);

// One owner's adaptive cut (RankTarget's rule): `full` holds nested factors (svd, power) of at
// least max_rank terms and errors[c][k] the exact error of their first k terms, k = 0 .. at
// least max_rank (truncation_errors; k = 0: the norm). `out` (which may be `full`) gets rank k,
// the smallest in [0, max_rank] whose errors meet `target` (choose_rank): the first k columns,
// errors[c][k], full's norm and no bound (-1: the bound at K does not apply to k terms). An
// owner without views (or texels) gets rank 0 and norm, error and bound 0, whatever the method
// (errors are not read). Target none: rank max_rank for every owner, empty ones included (their
// zero columns). Returns whether the owner is capped (is_capped).
bool cut_to_target(const OwnerFactors& full,
                   const std::array<std::vector<double>, kLightFieldChannels>& errors,
                   const RankTarget& target, int max_rank, OwnerFactors& out);

}  // namespace lfm
