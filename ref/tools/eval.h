// Accuracy of the whole pipeline against ground truth (`lfm eval`): one case is captured and
// resampled once, then factorized with every requested method and rank, tiled, rendered at
// the case's held-out render cameras (never captured) and compared with the analytic ground
// truth of the same cameras (capture.h render_view, 8-bit sRGB as the scanner writes).
//
// Counted pixels (per camera): those the object covers in the frame (plan_coverage) or in the
// truth image (not the case's background colour): empty background never inflates a score.
// psnr_db = 10 log10(255^2 / MSE), MSE pooled over every counted pixel, channel and camera.
// psnr_float_db: the same for render_float (no 8-bit quantization, no saturation), so the
// difference shows what the atlases' 8 bits cost.
//
// Seams (Options::seams): the case is also resampled triangle-centred, and both partitions
// are factorized with every requested rank of the first method. For every pair of 4-adjacent
// covered pixels, the jump between them in our image is compared with the jump in the truth:
// seam_rmse over pairs that straddle an edge between two visible triangles, interior_rmse
// over pairs inside one triangle (8-bit units). A partition whose neighbouring matrices
// disagree along shared edges (triangle-centred: each triangle's matrix is approximated on
// its own; LFM paper, section 3.1) shows it as seam_rmse above interior_rmse; the
// vertex-centred partition blends the three vertex maps with hat functions that are
// continuous across edges.
#pragma once

#include "ref/base/chart.h"
#include "ref/base/image_io.h"
#include "ref/factorization/factorization.h"
#include "ref/render/render.h"

#include <nlohmann/json_fwd.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace lfm {

struct EvalOptions {
  std::vector<std::string> methods = {"svd", "nmf", "power"};
  std::vector<int> ranks = {1, 2, 3};
  std::string profile = "exact";
  int view_resolution = 0;  // 0: the pipeline's default
  bool seams = true;
  bool with_float = true;
  int threads = 1;
  bool progress = false;
};

struct EvalCamera {
  std::string camera;
  double psnr_db = 0, psnr_float_db = 0;
  long long counted_pixels = 0;
};

struct EvalRun {
  std::string method, partition = "vertex-centred";
  int rank = 0;
  double psnr_db = 0, psnr_float_db = 0;  // pooled over cameras
  double factor_rel_error = 0;
  int term_passes = 0;
  double factor_s = 0;
  std::vector<EvalCamera> cameras;
};

struct SeamStats {
  std::string partition;
  int rank = 0;
  std::string method;
  double seam_rmse = 0, interior_rmse = 0;
  long long seam_pairs = 0, interior_pairs = 0;
  double psnr_db = 0;
};

struct EvalReport {
  std::string case_name;
  std::vector<std::string> cameras;
  int view_resolution = 0;
  double capture_s = 0, resample_s = 0;
  std::vector<EvalRun> runs;
  std::vector<SeamStats> seams;  // vertex-centred per rank, then triangle-centred per rank
};

// Throws std::runtime_error when the case has no render cameras (nothing held out to score).
EvalReport evaluate_case(const std::string& case_file, const EvalOptions& options);

// `lfm eval --json`: {"case", "cameras", "profile", "view_resolution", "capture_s",
// "resample_s", "runs": [...], "seams": [...]} (README "Accuracy against ground truth");
// psnr_float_db only when options.with_float.
nlohmann::json eval_report_json(const EvalReport& report, const EvalOptions& options);

// `lfm eval --chart`: PSNR of every vertex-centred run against its factorization time and
// against the passes it renders with, one line per method through its ranks.
Chart eval_chart(const EvalReport& report, const std::string& profile);

// PSNR from a sum of squared 8-bit differences over `samples` values (infinite -> 999).
double psnr_from_sse(double sse, double samples);

// Squared 8-bit differences of one frame over its counted pixels (the rule above: covered in
// `coverage` or not `background` in the truth), and how many values they cover.
struct FrameScore {
  double sse = 0, samples = 0;
  double psnr_db() const { return psnr_from_sse(sse, samples); }
};
FrameScore score_frame(const ImageU8& truth, const ImageU8& ours, const PlanCoverage& coverage,
                       const std::array<std::uint8_t, 3>& background);

}  // namespace lfm
