// Accuracy of the whole pipeline against ground truth (`lfm eval`), attributed stage by stage.
// One case is captured and resampled once, then factorized with every requested method and
// rank, tiled, rendered and scored (ref/studies/ACCURACY.md).
//
// Cameras. Held-out: the case's render cameras (never photographed), scored against the
// analytic ground truth (capture.h render_view, 8-bit sRGB as the scanner writes it).
// Captured: EvalOptions::captured rig cameras, evenly spaced over the rig (index
// floor((2q + 1) n / (2 Q)), q = 0..Q-1), scored against their photographs as the capture
// wrote them (the LFM paper's metric: how well the photographs are reproduced).
//
// Two truths at every held-out camera:
//  - `truth`: as photographed (kSupersamplePattern, box filter): what a photograph at that
//    camera would be, antialiased at silhouettes;
//  - `like`: the like-for-like truth, one sample at each pixel centre (PixelSampling::centre),
//    as the frame samples coverage and shading; the budget and the goals use this one.
//
// Regions (per camera, then pooled over the cameras):
//  - all: the object's pixels: covered in our frame (plan_coverage) or in the truth compared
//    with (any sample on the surface; for photographs: any sample of the scanner's render);
//  - interior: every pixel of the (2 kInteriorRadius + 1)^2 neighbourhood (inside the image)
//    covered in our frame and by the truth's pixel-centre sample;
//  - band: all but interior (the silhouette band);
//  - highlights: the brightest kHighlightFraction of the interior pixels pooled over the
//    cameras, by the like-for-like truth's Rec. 709 luma of the 8-bit values (ties: lower
//    camera, then lower pixel index).
// psnr = 10 log10(255^2 / MSE), MSE pooled over every pixel of the region, channel and camera;
// a float render is rounded to 8 bits first (every render is scored as the image it shows).
//
// The budget (`lfm eval --budget`), per run, PSNR against the like-for-like truth after each
// stage, the row's cost the drop from the row before (the costs add up to the first row minus
// the last):
//   photographs      the truth as photographed (8-bit, supersampled) at the held-out camera:
//                    the best the inputs can say about it
//   resampling       the resampled light field drawn without factorization (render.h
//                    render_light_field): the ceiling of every factorization
//   factorization    the factors at rank K in ideal float (render_float)
//   8-bit atlases    the same float evaluation of the quantized atlases (bytes / 255)
//   rasterization    the frame under the profile (8-bit framebuffer, rounding and clamping
//                    after every pass, fixed-point coverage)
//
// Partition (Options::partition, `--triangle-centred`): the runs, the ceiling and the budget
// use it (default vertex-centred, the pipeline's). Comparing the two ceilings separates what
// the vertex rings' shared view maps cost (a vertex's map holds only the views that see every
// triangle of its ring) from what the resampling of the photographs costs.
//
// Unseen surface: the pixels of our frame whose triangle no view saw (resampling.h: no
// samples), scored on their own against the like-for-like truth (EvalRun::unseen_db, the
// ceiling's EvalReport::ceiling_unseen_db), so that a capture's coverage is not mistaken for
// the pipeline's error. What those pixels show is resampling's fallback for unseen texels
// (ref/resampling/README.md, "Surface no view saw").
//
// Seams (Options::seams): the case is also resampled with the other partition, and both
// partitions are factorized with every requested rank of the first method. For every pair of 4-adjacent
// covered pixels, the jump between them in our image is compared with the jump in the truth:
// seam_rmse over pairs that straddle an edge between two visible triangles, interior_rmse
// over pairs inside one triangle (8-bit units). A partition whose neighbouring matrices
// disagree along shared edges (triangle-centred: each triangle's matrix is approximated on
// its own; LFM paper, section 3.1) shows it as seam_rmse above interior_rmse; the
// vertex-centred partition blends the three vertex maps with hat functions that are
// continuous across edges.
#pragma once

#include "ref/base/chart.h"
#include "ref/studies/eval_score.h"
#include "ref/base/image_io.h"
#include "ref/factorization/factorization.h"
#include "ref/pipeline/pipeline.h"
#include "ref/render/render.h"

#include <nlohmann/json_fwd.hpp>

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace lfm {

// Captured cameras scored against their photographs unless told otherwise.
inline constexpr int kDefaultCapturedCameras = 4;

struct EvalOptions {
  std::vector<std::string> methods = {"svd", "nmf", "power"};
  std::vector<int> ranks = {1, 2, 3};
  // When not empty: these (method, rank) runs in this order instead of methods x ranks (the
  // model library's settings); the seams then take the first run's method.
  std::vector<std::pair<std::string, int>> settings;
  std::string profile = "exact";
  int view_resolution = 0;        // 0: the pipeline's default
  ViewInterpolation view_interpolation = kProcessViewInterpolation;
  std::vector<int> sizes;         // size classes; empty: the pipeline's default
  int photo_width = 0, photo_height = 0;  // photograph size; 0: the case's rig size
  int captured = kDefaultCapturedCameras;  // captured cameras scored against photographs
  Partition partition = Partition::vertex_centred;  // of the runs, the ceiling and the budget
  // Above 0: the resampled mesh's vertices split along creases above this angle
  // (ref/scene/creases.h) before visibility; 0: the pipeline's mesh as read.
  double crease_angle_deg = 0;
  // Above 0: after the visibility, vertices whose rings share fewer than this fraction of
  // their least-seen face's views split (ref/resampling/ring_split.h); 0: none.
  double ring_share = 0;
  // Visibility rule 5 (ref/resampling/visibility.h): a small triangle that covers no depth
  // sample is tested at its footprint (the pipeline's default); off: it is unseen in that view.
  bool footprint_visibility = true;
  bool seams = true;
  bool with_float = true;         // the float renders (and so the budget's middle rows)
  std::string compress;           // the bundles' atlases compressed (ProcessOptions::compress)
  int align = 1;                  // the tiling's layout grain (ProcessOptions::align)
  int threads = 1;
  bool progress = false;
  // Called with every bundle of the runs in options.partition, before it is scored, and the
  // times of its factorization and tiling (the model library writes and measures it).
  std::function<void(const Bundle&, const StageTimes&)> on_bundle;
  // Called once after the runs with the case's light field and a scorer of any bundle of it
  // (the model library's bundles at a common target, ref/studies/library.h).
  std::function<void(const struct EvalContext&)> after_runs;
};

// What EvalOptions::after_runs gets: the case as resampled, and eval's scoring of a bundle
// tiled from it at the held-out cameras (like-for-like truth, the regions, the options'
// profile, fragments per frame).
struct EvalScore {
  RegionPsnr like;
  double fragments_per_frame = 0;
};
struct EvalContext {
  const PipelineInput& in;
  ResampledLightField& lf;
  const ProcessOptions& options;  // the runs' (resampling, float atlases)
  std::function<EvalScore(const Bundle&)> score;
};


struct EvalCamera {
  std::string camera;
  double psnr_db = 0, psnr_float_db = 0;  // all pixels, against `truth`
  double like_db = 0, interior_db = 0;    // all pixels / interior, against `like`
  long long counted_pixels = 0;
};

struct EvalRun {
  std::string method, partition = "vertex-centred";
  int rank = 0;
  double factor_rel_error = 0;  // light-field error of the float factors (relative Frobenius)
  int term_passes = 0;
  double factor_s = 0;
  RegionPsnr truth;         // the frame (profile) against the truth as photographed
  RegionPsnr like;          // the frame against the like-for-like truth (budget: rasterization)
  RegionPsnr float_like;    // render_float (budget: factorization)
  RegionPsnr atlas8_like;   // float evaluation of the 8-bit atlases (budget: 8-bit atlases)
  RegionPsnr float_truth;   // render_float against the truth as photographed
  RegionPsnr captured;      // the frame at the captured cameras against their photographs
  double unseen_db = kInfinitePsnr;  // the frame on unseen surface, against `like` (eval.h)
  double fragments_per_frame = 0;    // frame_stats' fragments, mean over the held-out cameras
  // The historical figures: all pixels against the truth as photographed.
  double psnr_db = 0, psnr_float_db = 0;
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
  std::vector<std::string> cameras;           // held out
  std::vector<std::string> captured_cameras;  // photographed ("view_NNNN")
  int view_resolution = 0;
  ViewInterpolation view_interpolation = ViewInterpolation::delaunay;
  std::vector<int> sizes;
  int photo_width = 0, photo_height = 0;
  std::string partition = "vertex-centred";  // of the runs' bundles and the ceiling
  double capture_s = 0, resample_s = 0;
  StageTimes times;           // capture, load, visibility, resample of the case
  long long texels = 0;       // resampled surface texels (ResampleDiagnostics)
  int triangles_unseen = 0;   // triangles no view saw
  int vertices = 0;           // of the resampled mesh, after any split
  double ring_share = 0;      // EvalOptions::ring_share
  RingSplitReport ring_split;
  long long unseen_pixels = 0;        // frame pixels on those triangles, over the held-out cameras
  double ceiling_unseen_db = kInfinitePsnr;  // the ceiling there, against `like`
  RegionPsnr photographs;     // the truth as photographed against the like-for-like truth
  RegionPsnr ceiling;         // the resampled light field unfactorized, against `like`
  RegionPsnr ceiling_truth;   // the same against the truth as photographed
  std::vector<EvalRun> runs;
  std::vector<SeamStats> seams;  // vertex-centred per rank, then triangle-centred per rank
};

// Throws std::runtime_error when the case has no render cameras (nothing held out to score).
EvalReport evaluate_case(const std::string& case_file, const EvalOptions& options);

// `lfm eval --json`: {"case", "cameras", "captured_cameras", "profile", "view_resolution",
// "view_interpolation", "partition", "sizes", "photo_size", "capture_s", "resample_s", "texels",
// "triangles_unseen", "vertices", "ring_split": {"share", "rings_poor", "vertices_split",
// "vertices_added"}, "unseen": {"pixels", "ceiling_db"}, "photographs", "ceiling",
// "ceiling_truth", "runs": [... "unseen_db" ...], "seams": [...]}; a region set is {"all", "interior", "band",
// "highlights"} in dB plus "pixels" (ref/studies/ACCURACY.md).
nlohmann::json eval_report_json(const EvalReport& report, const EvalOptions& options);

// One budget row: PSNR after the stage (per region) and the cost of the stage (the drop from
// the row before; the first row has none).
struct BudgetRow {
  std::string stage, detail;
  RegionPsnr psnr;
  std::array<double, kRegionCount> cost_db{};
};
// The budget of one run in the report's partition (needs the float renders: options.with_float).
std::vector<BudgetRow> eval_budget(const EvalReport& report, const EvalRun& run,
                                   const std::string& profile);
// The budget as a chart: PSNR after each stage, one line per region.
Chart budget_chart(const EvalReport& report, const std::vector<std::vector<BudgetRow>>& budgets,
                   const std::vector<std::string>& run_names);

// The stage of a budget that costs the most interior PSNR (rows after the photographs).
const BudgetRow& costliest_stage(const std::vector<BudgetRow>& budget);

// `lfm eval --chart`: PSNR of every run in the report's partition against its factorization time and
// against the passes it renders with, one line per method through its ranks.
Chart eval_chart(const EvalReport& report, const std::string& profile);


}  // namespace lfm
