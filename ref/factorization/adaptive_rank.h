// Adaptive rank (issue 12, "model no more than a scene needs"): the rank of each owner's
// factorization chosen from a target (RankTarget below) instead of one K for
// the whole mesh. The rule, once: owner o gets the smallest k in [0, K] whose factors meet the
// target over its three channels together (RankTarget's comment gives the two measures).
//
// svd and power produce nested factorizations: their first k terms are (up to the solver's
// tolerance) the rank-k result, because the terms are ordered by energy and each is optimal
// given the ones before it (Eckart-Young for svd; deflation for power). So one factorization
// at K serves every k, and the error of its first k terms is computed exactly from the matrix
// (truncation_errors); cut_to_target (factor_light_field.h) makes that cut, the one both
// FactorLightField and truncate_factors (truncate.h) use. nmf is not nested (the best rank-2
// NMF is not the best rank-3 one truncated), so it is factorized at k = 1, 2, ... until the
// target is met.
#pragma once

#include "ref/resampling/decomposition.h"
#include "ref/resampling/resampling.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace lfm {

// Adaptive rank (`--target-error E`, `--target-psnr P`, `--max-rank K`): every owner gets the
// smallest rank k_o in [0, K] whose factors meet the target over its three channels together,
// K = FactorOptions::rank being the most any owner may have:
//  - rel_error: sqrt(sum_c error_c(k)^2 / sum_c norm_c^2) <= value (the relative Frobenius
//    error of the owner's light field; an owner with a zero light field gets rank 0);
//  - psnr: 10 log10(1 / mse(k)) >= value, mse(k) = sum_c error_c(k)^2 / (3 rows cols), the
//    light field's values being in [0, 1] (an absolute target: dark owners need fewer terms).
// kind none: every owner gets K (the fixed-rank pipeline).
struct RankTarget {
  enum class Kind : std::uint8_t { none, rel_error, psnr };
  Kind kind = Kind::none;
  double value = 0;
  bool active() const { return kind != Kind::none; }
};

// The most terms an owner gets under a target unless --max-rank says otherwise: twice the
// largest rank the README's evaluations use (K = 4); every term costs 2-4 passes per slot, so
// a target that would need more is better met by a finer view map. Owners that stop at the
// cap without meeting the target are counted (LightFieldFactors::capped).
inline constexpr int kDefaultMaxRank = 8;

// ||A - sum_{i<k} surface_i view_i^T||_F for k = 0 .. surface.cols(), in double, exactly:
// ||A||^2 - 2 sum_{i<k} surface_i^T A view_i + sum_{i,l<k} (surface_i . surface_l)(view_i . view_l),
// clamped at 0 (the three sums cancel to rounding when the factors reproduce A).
std::vector<double> truncation_errors(const Eigen::MatrixXf& a, const Eigen::MatrixXf& surface,
                                      const Eigen::MatrixXf& view);
// The same for channel ch of a matrix given column by column (decomposition.h): bit for bit
// truncation_errors(light_field_matrix(lf, o).channel[ch], surface, view), with one column in
// memory at a time.
std::vector<double> truncation_errors(const LightFieldColumns& a, int ch, const Eigen::MatrixXf& surface,
                                      const Eigen::MatrixXf& view);

// Whether errors err_c (one per channel) of an owner whose matrices have `entries` values per
// channel and norms norm_c meet the target. kind none: always false (the caller keeps K).
bool meets_target(const RankTarget& target, const std::array<double, kLightFieldChannels>& error,
                  const std::array<double, kLightFieldChannels>& norm, double entries);

// The smallest k in [0, K] whose errors[c][k] meet the target (K = errors[c].size() - 1 when
// none does).
int choose_rank(const RankTarget& target,
                const std::array<std::vector<double>, kLightFieldChannels>& errors,
                const std::array<double, kLightFieldChannels>& norm, double entries);

// Whether an owner that stops at rank k with errors err_c is capped (LightFieldFactors::capped):
// k is max_rank, the most it may have, and its factors still miss the target. Kind none:
// false (there is no target to miss).
bool is_capped(const RankTarget& target, int k, int max_rank,
               const std::array<double, kLightFieldChannels>& error,
               const std::array<double, kLightFieldChannels>& norm, double entries);

// Parses "--target-error E" / "--target-psnr P" values for the command line: throws
// std::invalid_argument naming the option when E is not in (0, 1) or P not in (0, 200].
RankTarget rank_target_error(double e);
RankTarget rank_target_psnr(double p);
// "error=0.02", "psnr=40" (sweep rows, the manifest), "" for none.
std::string to_string(const RankTarget& t);

}  // namespace lfm
