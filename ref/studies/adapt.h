// `lfm adapt`: modelling no more than a scene needs, measured. A fixed-rank bundle (K terms for
// every vertex) against the adaptive-rank bundle (adaptive_rank.h: each vertex the smallest
// rank that meets a light-field PSNR target, at most max_rank) whose interior PSNR at the
// case's held-out cameras matches it within tolerance_db: what the adaptive one saves in bytes
// and in fragments per frame. The target is found by bisection: the interior PSNR rises with
// the target (every owner's rank is non-decreasing in it), so the lowest target whose bundle
// reaches the fixed bundle's interior PSNR less the tolerance is taken (a lower target stores
// less); matched when it also lies within the tolerance above. Both bundles are written (OUT/fixed, OUT/adaptive) and are
// what `lfm process --rank K` and `lfm process --target-psnr P --max-rank M` write.
//
// Scoring is `lfm eval`'s (eval_targets.h): the like-for-like truth, the interior region, the
// exact profile; fragments are frame_stats' (render/frame_stats.h).
#pragma once

#include "ref/pipeline/pipeline.h"

#include <nlohmann/json_fwd.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace lfm {

// The README's "same interior PSNR" (issue 12: within 0.1 dB).
inline constexpr double kAdaptToleranceDb = 0.1;
// Bisection steps and bracket (light-field PSNR, dB, about the fixed bundle's own): 10 dB in
// 7 halvings resolve the target to 0.08 dB. The bracket sits mostly below the fixed bundle's
// light-field PSNR because an adaptive bundle spends its error where it costs least: on the
// bunny (svd K = 3, light field 49.5 dB) the match lies near 45 dB, and a bracket of 49.5 +- 4
// dB never went low enough (every try above the fixed interior PSNR by 0.19 dB or more).
inline constexpr int kAdaptMaxSteps = 7;
inline constexpr double kAdaptBracketBelowDb = 8;
inline constexpr double kAdaptBracketAboveDb = 2;

struct AdaptOptions {
  std::string method = kProcessMethod;  // the pipeline's (pipeline.h)
  int rank = kProcessRank;              // K of the fixed bundle: the pipeline's
  int max_rank = 0;              // the adaptive bundle's cap; 0: 2 K
  int view_resolution = 0;       // 0: the pipeline's
  ViewInterpolation view_interpolation = kProcessViewInterpolation;
  std::vector<int> sizes;        // empty: the pipeline's
  double tolerance_db = kAdaptToleranceDb;
  int threads = 1;
  bool progress = false;
};

struct AdaptBundle {
  std::string setting;           // "svd K=3", "svd psnr=41.2 K<=6"
  double target_psnr = 0;        // 0: fixed rank
  double light_field_psnr = 0;   // of the factors against the resampled light field (dB)
  double mean_rank = 0;
  std::vector<int> rank_histogram;  // owners per rank 0..K
  long long bytes = 0, surface_bytes = 0, view_bytes = 0, manifest_bytes = 0;
  int term_passes = 0;
  long long pass_triangles = 0;  // triangles drawn over every term pass
  double fragments_per_frame = 0;  // mean over the held-out cameras
  double all_db = 0, interior_db = 0, band_db = 0, highlights_db = 0;  // like-for-like truth
  double factor_s = 0;
};

struct AdaptResult {
  std::string case_name;
  std::vector<std::string> cameras;
  AdaptBundle fixed, adaptive;
  std::vector<AdaptBundle> steps;  // every adaptive bundle tried, in order
  bool matched = false;            // |adaptive - fixed| interior <= tolerance
};

// Captures the case into OUT/capture, resamples once, writes OUT/fixed and OUT/adaptive.
AdaptResult run_adapt(const std::string& case_file, const AdaptOptions& options,
                      const std::filesystem::path& out);

nlohmann::json adapt_json(const AdaptResult& r);
// The comparison as the README prints it: both rows, and the savings in percent.
std::string adapt_text(const AdaptResult& r);

}  // namespace lfm
