// `lfm sweep`: the pipeline over a grid of settings (method x rank or rank target x view-map
// resolution x size classes), each setting tiled, written (for its bytes) and scored at the
// case's held-out cameras as `lfm eval` scores (eval_targets.h: the same truths, regions and
// masks). Every stage result a setting does not change is computed once:
//   capture + geometry (read_input)            once per sweep
//   visibility + resampling (resample_input)   once per (view resolution, size set)
//   factorization                              svd, power: once per (method) there, at the
//                                              group's largest fixed rank; nmf: per (rank or
//                                              target)
//   tiling, bundle, frames, scores             per setting
// svd and power are nested (adaptive_rank.h): a fixed row at a rank K' below the group's
// largest fixed rank K, and a target row allowing at most K' <= K terms per owner, are
// truncations of the rank-K factorization (ref/factorization/truncate.h: each owner's first K'
// columns, errors exact from the matrices). A truncated row equals a rank-K' run to within the
// solver's tolerance (power: the same first K' deflation steps, unless the energy order moves
// a term that did not converge; fast svd: a larger block captures the top K' directions as
// well or better, kProcessSvdTol); a target row with K' = K is bit for bit the target run
// (which factorizes at K and truncates). SweepRow::factor_source says which rows were cut.
// nmf is not nested (its terms are coupled): one factorization per fixed row; a target row
// whose ranks 1 .. K are all fixed rows of the group is composed from their factors
// (compose_by_rank: what the adaptive run would factorize again).
//
// Resumable: DIR/sweep.csv is rewritten (atomically) after every setting; a rerun keeps the
// rows already there (keyed by SweepSetting::key) and computes only the missing ones. Rows are
// deterministic except the time columns (sweep_time_columns).
#pragma once

#include "ref/factorization/factor_light_field.h"
#include "ref/pipeline/pipeline.h"
#include "ref/resampling/view_resampling.h"
#include "ref/studies/eval.h"

#include <nlohmann/json_fwd.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace lfm {

// The largest rank of the target rows unless --max-rank says otherwise, and of the ranks grid.
inline constexpr int kSweepDefaultMaxRank = 4;
// The knee of a Pareto front (cost ascending, PSNR ascending): the first front point after
// which the PSNR gained per unit of cost (the slope of the next segment) drops below this
// fraction of the front's mean slope (first point to last): past it, each dB costs more than
// twice what it cost on average.
inline constexpr double kKneeSlopeFraction = 0.5;

// The key of a row: what was run.
struct SweepSetting {
  std::string method;           // "svd", "nmf", "power"
  std::string target = "fixed";  // "fixed", "rel_error" or "psnr" (RankTarget::Kind)
  double target_value = 0;      // the target (0 for fixed)
  int rank = 0;                 // fixed: K; a target: the most any owner may have
  int view_resolution = 0;      // N
  ViewInterpolation view_interpolation = ViewInterpolation::delaunay;
  std::vector<int> sizes;       // size classes
  // How the atlases are stored (budget_compression.h CompressionSetting::name): "none",
  // "vq4x256", "bc1", "vq4x256+bc1". Every compression of one factorization shares it.
  std::string compression = "none";
  // "method/target/value/rank/N/interpolation/sizes" with numbers as the CSV writes them, and
  // "/compression" unless it is "none" (so the rows of sweeps without compression keep their key).
  std::string key() const;
  // The same without the compression: the factorization and tiling a row shares.
  std::string factor_key() const;
  std::string label() const;  // short, for charts: "svd K=2 N=16", "nmf e<=0.02 N=16 mls vq4x256"
};

// The `manifest` column of a compressed row counted as this build writes it (ref/bundle/README.md
// "Compact manifest": manifest_arrays.bin's second form).
inline constexpr const char* kManifestCompact = "compact2";

struct SweepRow {
  SweepSetting setting;
  double mean_rank = 0;  // owners' mean rank (the fixed rank unless a target chose)
  // Seconds. capture_s is the sweep's one capture (every row computed in that run shows it),
  // visibility_s and resample_s the resampling of the row's (N, sizes); `shared` names them and
  // any other stage whose result (and time) the row shares with other rows.
  double capture_s = 0, visibility_s = 0, resample_s = 0, factor_s = 0, tile_s = 0, write_s = 0;
  std::string shared = "capture+visibility+resample";
  // "direct" (factorized for this row), "truncated from K=4" (cut from the group's rank-4
  // factorization: svd, power) or "composed from K=1..4" (nmf target rows). factor_s is then
  // the cutting or composing's own time (the first truncated row of a group and method in a
  // run also carries the one pass over the matrices that computes every truncation's exact
  // errors); the rank-4 factorization's time is the K = 4 row's.
  std::string factor_source = "direct";
  long long bundle_bytes = 0, surface_bytes = 0, view_bytes = 0, manifest_bytes = 0;
  int term_passes = 0;
  // Texture memory of the atlases (budget_compression.h): RGBA8, or BC1 blocks; and, for the
  // paper's ratios, the raw resampled light field and the photographs at one byte a value
  // (light_field_bytes, photograph_bytes). -1: unknown (rows of a sweep.csv without them).
  long long gpu_bytes = -1, light_field_bytes = -1, photo_bytes = -1;
  double compress_s = 0;  // compressing the atlases (VQ, BC1), seconds
  // manifest_bytes counts "full" (manifest.json), kManifestCompact (manifest.json and
  // manifest_arrays.bin in the form `lfm process --compress` writes, LFMARR2) or "compact"
  // (the compact manifest's first form, LFMARR1: rows kept as they were counted). A kept
  // compressed row read as "full" (a sweep.csv written before the column) is recounted by a
  // rerun: its setting re-tiled, its manifest counted from compressed_layout, nothing coded.
  std::string manifest_form = "full";
  double fragments_per_frame = 0;  // frame_stats.h, mean over the held-out cameras
  double frame_ms = 0;             // render_frame (exact profile), mean over the held-out cameras
  // PSNR (dB) against the like-for-like truth at the held-out cameras, per region, and the
  // frame against the photographs at the captured cameras (all pixels).
  double psnr_all = 0, psnr_interior = 0, psnr_band = 0, psnr_highlights = 0, psnr_captured = 0;
  double rel_error = 0;  // the factors' light-field relative error (LightFieldFactors)
  // Eckart-Young bound at the row's rank (-1: unknown): from an svd row's factors
  // (sweep_bound_from_svd; its float sigmas resolve it to about 1e-4 of the light field's
  // norm, so it is capped at the svd's own error, which can only be above the true bound);
  // other methods take the svd row's of the same (K, N, sizes).
  double ey_bound = -1;
  std::string bound_source;  // "svd factors", "svd row", "" (unknown)
  int fallbacks = 0, not_converged = 0;
};

struct SweepOptions {
  std::vector<std::string> methods = {"svd", "nmf", "power"};
  std::vector<int> ranks = {1, 2, 3, 4};
  std::vector<double> target_errors, target_psnrs;  // adaptive rows (RankTarget)
  int max_rank = kSweepDefaultMaxRank;              // their largest rank
  std::vector<int> view_resolutions = {kProcessViewResolution};  // the pipeline's default (pipeline.h)
  std::vector<ViewInterpolation> view_interpolations = {kProcessViewInterpolation};  // likewise
  std::vector<std::vector<int>> size_sets = {{}};   // {} : the pipeline's default
  // Compression settings (budget_compression.h), each applied to every setting's atlases.
  std::vector<std::string> compressions = {"none"};
  int captured = kDefaultCapturedCameras;           // captured cameras (eval.h)
  int threads = 1;
  bool progress = false;
  bool keep_bundles = false;  // DIR/bundles/<setting>/ instead of a scratch folder removed
  bool stability = true;      // also write DIR/stability.json (run_stability, unless present)
};

struct SweepResult {
  std::string case_name;
  std::vector<std::string> cameras, captured_cameras;  // empty when nothing was computed
  std::vector<SweepRow> rows;  // the grid in order, then rows of DIR/sweep.csv outside it
  int computed = 0, reused = 0;  // rows this run computed / kept from DIR/sweep.csv
  double seconds = 0;
};

// Throws std::invalid_argument naming the option for a grid that cannot run (no method, a rank
// outside 1..16, an unknown method, a bad view resolution, size set or compression, a setting
// twice).
void check_sweep_options(const SweepOptions& options);

// Runs the grid into `out` (created): sweep.csv, sweep.json, stability.json. Throws
// std::invalid_argument naming the option for a bad grid, std::runtime_error naming the file.
SweepResult run_sweep(const std::string& case_file, const SweepOptions& options,
                      const std::filesystem::path& out);

// ---- the file format (sweep_io.cpp) ------------------------------------------------------
std::vector<std::string> sweep_columns();       // CSV header, in order
std::vector<std::string> sweep_time_columns();  // the columns that vary between runs
std::string sweep_csv(const std::vector<SweepRow>& rows);
// Throws std::runtime_error naming the file and line for a header or value it cannot read.
std::vector<SweepRow> read_sweep_csv(const std::filesystem::path& csv);
nlohmann::json sweep_row_json(const SweepRow& row);
// {"case", "cameras", "captured_cameras", "computed", "reused", "seconds", "columns",
// "time_columns", "rows", "pareto": {"bytes": ..., "frame_time": ...}} (ref/studies/SWEEP.md).
nlohmann::json sweep_json(const SweepResult& result);

// Eckart-Young bound of svd factors: per owner and channel sqrt(norm^2 - sum_k sigma_k^2),
// sigma_k = |view column k| (surface columns are unit), pooled as the relative error is.
double sweep_bound_from_svd(const LightFieldFactors& factors);

// ---- Pareto front and knee (sweep_io.cpp) ------------------------------------------------
// bytes: the bundle's file bytes; gpu_bytes: its atlases' texture memory (rows without it
// are left out of that front).
enum class SweepCost { bytes, frame_time, gpu_bytes };
struct ParetoFront {
  std::vector<std::size_t> rows;  // indices into the rows, cost ascending (PSNR ascending)
  long knee = -1;                 // index into `rows` (-1: empty front)
};
// The rows no other row beats on both cost and interior PSNR (ties: the earlier row).
ParetoFront pareto_front(const std::vector<SweepRow>& rows, SweepCost cost);
double sweep_cost(const SweepRow& row, SweepCost cost);  // bundle bytes, or frame ms, or GPU bytes
// The front as text, one setting a line, the knee marked (what `lfm sweep` and `lfm chart` print).
std::string pareto_text(const std::vector<SweepRow>& rows, SweepCost cost);

// ---- the recommendation (sweep_recommend.cpp, `lfm sweep --recommend DB`) -----------------
// "Which method and rank should I use for my scene?": of the rows, the cheapest on disk (fewest
// bundle bytes; ties: the higher interior PSNR, then the earlier row) whose interior PSNR
// against the like-for-like truth reaches the target. It is on the bytes front (pareto_front)
// by construction. When no row reaches the target, the knee of the bytes/interior front: the
// point past which each dB costs more than twice what it cost on average.
struct SweepRecommendation {
  double interior_psnr_db = 0;  // the target
  long row = -1;                // index into the rows: the recommended one (-1: no rows)
  bool reached = false;         // row reaches the target (false: row is the knee)
  int reaching = 0;             // how many rows reach it
  long best = -1;               // the row of the highest interior PSNR (-1: no rows)
};
SweepRecommendation recommend_setting(const std::vector<SweepRow>& rows, double interior_psnr_db);
// What `lfm sweep --recommend` prints: the setting in words (method, rank or target, view
// resolution, interpolation, sizes), its bytes, term passes and PSNRs, and why it was chosen.
std::string recommendation_text(const std::vector<SweepRow>& rows, const SweepRecommendation& r);
// `lfm sweep --recommend DB --json`'s "recommendation": {"interior_psnr_at_least", "reached",
// "choice" ("cheapest reaching the target" | "knee of the bytes front" | null), "reaching",
// "best_interior_psnr" (null without rows), "setting" (sweep_row_json of the row, or null),
// "process_options" (the row's setting as `lfm process` options; absent without a row)}.
// Only with --recommend: sweep.json and the JSON without it do not have it.
nlohmann::json recommendation_json(const std::vector<SweepRow>& rows, const SweepRecommendation& r);

}  // namespace lfm
