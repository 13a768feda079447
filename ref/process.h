// The whole pipeline, capture to bundle (`lfm process`): ReadCalibFile, ParseSDF, GenVerInfo,
// CalcVisibility, ResampleLF, CalcDecomp (matrices + factorization), TileToImage.
// Every stage's result stays available (Processed) so that `lfm eval` and the benchmarks can
// factorize one resampled light field with several methods without resampling again.
#pragma once

#include "ref/bundle.h"
#include "ref/case.h"
#include "ref/factor_light_field.h"
#include "ref/factorization.h"
#include "ref/frames.h"
#include "ref/resampling.h"

#include <filesystem>
#include <optional>
#include <string>

namespace lfm {

// NMF stopping rule inside the pipeline (lfm process, eval, golden), unless --tol / --max-iter
// say otherwise: the atlases are 8-bit, so a factorization converged to a relative error
// decrease of 1e-6 (factorization.h's default, for studying NMF itself) buys nothing visible.
// Measured on three bunny vertex matrices (~1200-2100 x 812, K = 3): at tol 1e-3 / 100 sweeps
// the light-field error is within 4% of itself at convergence (0.6165% vs 0.5934% on vertex
// 5) for 1/28 of the time.
inline constexpr double kProcessNmfTol = 1e-3;
// View-map resolution of the pipeline (lfm process, eval, golden) unless --view-res says
// otherwise. Measured on the bunny (300 views, about 95 per vertex map; svd K = 3, held-out
// camera "front"): PSNR against ground truth 31.20 dB at N = 16, 31.25 dB at N = 32, for 1/6
// of the factorization time (19 s against 116 s). A 16 x 16 grid already samples the view
// map about twice as densely as the views themselves (cell 0.125 against a mean view spacing
// of sqrt(pi / 95) = 0.18 in view-map units); 32 models more than the capture holds.
inline constexpr int kProcessViewResolution = 16;
inline constexpr int kProcessNmfMaxIter = 100;

struct ProcessOptions {
  // Threads and progress are taken from here; the view resolution defaults to the pipeline's.
  ResampleOptions resample = [] {
    ResampleOptions r;
    r.view_resolution = kProcessViewResolution;
    return r;
  }();
  factor::FactorOptions factor;  // method and rank; compute_bound is forced off (a dense SVD
                                 // of every matrix would cost more than the whole pipeline)
  bool float_atlases = true;     // keep float atlases (write_bundle writes them)
};

struct StageTimes {
  double capture_s = 0, load_s = 0, visibility_s = 0, resample_s = 0, factor_s = 0,
         tile_s = 0, write_s = 0;
  double total() const {
    return capture_s + load_s + visibility_s + resample_s + factor_s + tile_s + write_s;
  }
};

// Resampling of a capture folder (capture.h layout); a case is captured first into
// `capture_dir` (created).
ResampledLightField resample_input(const std::string& input, const std::filesystem::path& capture_dir,
                                   const ResampleOptions& options, std::optional<Case>* case_out,
                                   StageTimes* times);

// Factorization and tiling of a resampled light field into a bundle (named after the case,
// with its render cameras and background when a case is given).
// With release_samples, the resampled textures' samples are freed once factorized (the
// tiling needs only the light field's layout), which lowers the pipeline's peak memory.
Bundle bundle_light_field(ResampledLightField& lf, const std::optional<Case>& c,
                          const ProcessOptions& options, StageTimes* times,
                          LightFieldFactors* factors_out = nullptr, bool release_samples = false);

// The default folder a case is captured into when processed: OUT/capture.
std::filesystem::path default_capture_dir(const std::filesystem::path& out);

}  // namespace lfm
