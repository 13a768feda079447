// The model library run (`lfm library`): every stage of the pipeline evaluated on a folder of
// real meshes of different size (the seed's conclusion: "the algorithm on a library of 3-D
// models ... and its efficiency there"). For every mesh (*.obj, *.off, *.ply, *.stl; in byte
// order of the file names), in one process or split into shards that merge deterministically:
//
//   1. mesh_verdict (scene/auto_case.h): skipped, with the reason, unless closed, manifold,
//      consistently oriented, undamaged and at most max_triangles triangles;
//   2. auto_case: normalized into the unit sphere, a rig of `views` cameras of size^2 pixels,
//      three held-out render cameras, the default material (or --material);
//   3. the pipeline (pipeline/pipeline.h): capture, ParseSDF + GenVerInfo (load),
//      CalcVisibility, ResampleLF once; then per setting (method, rank) CalcDecomp,
//      TileToImage and write_bundle (8-bit atlases, no float/), whose files' bytes are counted;
//   4. accuracy at the held-out cameras (studies/eval.h: the counted pixels and pooled PSNR of
//      `lfm eval`), in one function, library_accuracy (library.cpp).
//
// Outputs in OUT (every file written atomically):
//   library.csv, library.md  the table: one row per mesh and setting (accuracy, light-field
//                            error, term passes, bundle bytes) and every skipped mesh with its
//                            reason. No time: equal byte for byte whatever the machine, the
//                            thread count or the sharding (merge of shards == one run)
//   times.csv, times.md      seconds per stage and mesh, and each stage's fitted growth
//                            exponent (least squares of log time on log triangles x views)
//   accuracy.svg, bytes.svg, times.svg   charts (base/chart.h, gnuplot) against triangles x views
//   results.json             everything above, full precision: what `lfm library merge` reads
//
// Sharding: with shard i/n (0 <= i < n), the run takes the meshes at positions p (0-based, in
// the order above, after --count) with p mod n == i; results.json says so. merge_library reads
// the shards' results.json, checks that they come from the same mesh list and settings and
// cover every mesh once, and writes the outputs as one run would.
#pragma once

#include "ref/resampling/ring_split.h"
#include "ref/resampling/view_resampling.h"
#include "ref/scene/auto_case.h"
#include "ref/scene/creases.h"

#include <nlohmann/json_fwd.hpp>

#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace lfm {

// The reduced setting grid: svd at K = 1 and K = 3 (the first term carries most of the light
// field, the third is where the bunny's PSNR flattens, ref/studies/ACCURACY.md); nmf and power reach
// the same PSNR (within 0.02 dB on the bunny) at 3-4 times svd's cost, so they add time, not
// information, to a study of growth with mesh size.
struct LibrarySetting {
  std::string method = "svd";
  int rank = 1;
};
inline std::vector<LibrarySetting> default_library_settings() { return {{"svd", 1}, {"svd", 3}}; }

// View maps and the view fit of the library run are the pipeline's own (pipeline.h
// kProcessViewResolution, kProcessViewInterpolation: a resolution per vertex from its views'
// spacing, the MLS fit), so that the library measures the pipeline a user runs.
// Size classes of the library run: S - 1 >= the longest projected edge (resampling.h); at
// 256 x 256 a 50,000-triangle mesh has edges of 1-3 pixels, and S = 4 (10 texels) holds them:
// the pipeline's smallest class, 8 (36 texels), would make 3.6 times more samples than the
// photographs resolve.
inline std::vector<int> library_size_classes() { return {4, 8, 16, 32, 64}; }
inline constexpr std::size_t kLibraryMaxTriangles = 60000;

// What each mesh needs (LIBRARY.md, "What each mesh needs"): adaptive-rank svd bundles
// (adaptive_rank.h, a light-field PSNR target per owner, at most kLibraryAdaptiveMaxRank terms)
// on a ladder of targets, from one factorization at the cap truncated per target
// (truncate.h); the bundle a mesh needs for an interior PSNR is the ladder's one of fewest
// bytes that reaches it. The cap is twice the fixed K = 3; the ladder spans the light-field
// PSNR of the library's K = 1 to beyond its K = 3 fits (about 30 to 45 dB on the meshes of
// cases/library) in 6 dB steps: three rungs and the cap keep the library run within the
// time LIBRARY.md states on the shared machine, each rung costing a tiling, a bundle write
// and three frames.
inline constexpr int kLibraryAdaptiveMaxRank = 6;
inline std::vector<double> library_adaptive_ladder() { return {32, 38, 44}; }
// The common target: the interior PSNR (like-for-like truth) every mesh's adaptive bundle is
// asked to reach: 3 dB under the library's median interior at svd K = 3 (32.95 dB,
// cases/library), rounded down, so that every mesh whose resampling allows it says what it
// needs: 31 of the 33 reach 30 dB (the two whose ceilings lie below it do not), 23 would reach
// 32 (LIBRARY.md, "What each mesh needs").
inline constexpr double kLibraryTargetInteriorDb = 30;
// Growth exponents are also fitted over the meshes of at least this many triangles, where the
// fixed cost per view (capture of empty pixels, reading photographs) no longer dominates.
inline constexpr int kGrowthFitMinTriangles = 2000;

struct LibraryOptions {
  std::filesystem::path meshes;  // the folder
  std::filesystem::path out;
  int count = 0;                 // 0: every mesh; else the first `count` in order
  int shard = 0, shards = 1;     // this run takes positions p with p mod shards == shard
  AutoCaseOptions case_options;  // views, size, material
  std::size_t max_triangles = kLibraryMaxTriangles;
  std::vector<LibrarySetting> settings = default_library_settings();
  // Vertices split along creases above this angle before resampling (0: none); the library's
  // default, measured in LIBRARY.md "Sharp edges".
  double crease_angle_deg = kCreaseAngleDegrees;
  // After the visibility, vertices whose rings share fewer than this fraction of their
  // least-seen face's views split (ref/resampling/ring_split.h; 0: none); the library's
  // default, measured in LIBRARY.md "Rings that share few views".
  double ring_share = kRingShareFraction;
  int threads = 1;
  bool progress = false;
};

// PSNR per region of eval.h (all, interior, band, highlights), against the like-for-like truth.
using RegionDb = std::array<double, 4>;

struct LibraryRun {  // one setting on one mesh
  std::string method;
  int rank = 0;
  double psnr_db = 0;             // all pixels against the truth as photographed (eval's psnr_db)
  RegionDb like{};                // the frame against the like-for-like truth
  double unseen_db = 0;           // the frame on unseen surface (999: no such pixel)
  double factor_interior_db = 0, atlas8_interior_db = 0;  // the budget's middle rows (interior)
  std::string costliest;          // the budget's stage that costs the most interior PSNR
  double costliest_db = 0;        // and its cost
  double factor_rel_error = 0;
  int term_passes = 0;
  double fragments_per_frame = 0;
  long long bundle_bytes = 0;
  double factor_s = 0, tile_s = 0, write_s = 0;  // times: never in library.csv / .md
};

// One adaptive bundle of the ladder (library_adaptive_ladder; target 0: every owner at the cap).
struct LibraryAdaptive {
  double target = 0;              // light-field PSNR target (dB)
  double mean_rank = 0;
  int max_rank = 0;               // the most terms any owner got
  long long bytes = 0;
  double fragments_per_frame = 0;
  RegionDb like{};
};

struct LibraryMesh {
  int position = 0;               // in the whole ordered list (after --count)
  std::string file;               // file name in the folder
  std::string status;             // "ok", "skipped", "failed"
  std::string reason;             // skipped / failed: why
  std::string notes;              // repairs (auto_case.h)
  long long triangles = 0, vertices = 0;
  int views = 0, size = 0;
  long long texels = 0;           // surface texels of the resampled light field
  int triangles_unseen = 0;
  long long ring_vertices_added = 0;  // vertices the ring split added (ring_split.h)
  long long unseen_pixels = 0;    // frame pixels on unseen triangles, over the held-out cameras
  RegionDb photographs{};         // the photographs against the like-for-like truth (budget row 1)
  RegionDb ceiling{};             // the resampled light field unfactorized (budget row 2)
  double ceiling_unseen_db = 0;
  std::string view_maps;          // the view-map resolutions chosen: "8x8: 120, 16x16: 30"
  double views_per_map_mean = 0;  // views in an owner's view map (a vertex ring's common views)
  int views_per_map_min = 0;
  std::vector<LibraryRun> runs;
  std::vector<LibraryAdaptive> adaptive;  // the ladder, then the cap (target 0)
  double capture_s = 0, load_s = 0, visibility_s = 0, resample_s = 0;  // times
};

struct LibraryResult {
  std::vector<std::string> meshes;  // every mesh file in order (after --count)
  int views = 0, size = 0;
  double crease_angle_deg = 0;      // LibraryOptions::crease_angle_deg
  double ring_share = 0;            // LibraryOptions::ring_share
  std::string material;             // the material's JSON (compact text)
  std::size_t max_triangles = 0;
  std::vector<LibrarySetting> settings;
  int shard = 0, shards = 1;
  std::vector<LibraryMesh> results;  // the meshes of this shard (or all), in position order
};

// The mesh files of `folder` in the library's order (byte order of the names); throws naming
// the folder when it cannot be listed or holds no mesh.
std::vector<std::string> library_mesh_files(const std::filesystem::path& folder);

// The output rule of --out (raster/atomic_file.h): a folder is refused, before any work, when
// a file it holds under one of the library's output names is not one lfm library wrote.
struct OutputFolderRule;
const OutputFolderRule& library_folder_rule();

// Runs the library (or one shard of it) and writes OUT.
LibraryResult run_library(const LibraryOptions& options);

// Reads each folder's results.json, checks them (same meshes and settings, shards of one
// split, every mesh once) and writes the outputs into `out` as one run would.
LibraryResult merge_library(const std::vector<std::filesystem::path>& shard_dirs,
                            const std::filesystem::path& out);

// Writes every output of `result` into `out` (created); library_report.cpp.
void write_library_outputs(const LibraryResult& result, const std::filesystem::path& out);

// What each mesh needs (library_adaptive.cpp): the ladder of adaptive bundles of one mesh,
// scored by eval at its held-out cameras (EvalOptions::after_runs), each written into
// `scratch` to count its bytes (removed after); the one of fewest bytes whose interior PSNR
// reaches `target_db` (nullptr: none does).
struct EvalContext;
struct ResampleDiagnostics;
std::vector<LibraryAdaptive> library_adaptive_ladder_run(const EvalContext& cx,
                                                         const std::filesystem::path& scratch, int threads);
const LibraryAdaptive* library_needed(const LibraryMesh& m, double target_db);
// The view-map resolutions a resampling chose, with their counts: "8x8: 120, 16x16: 30".
std::string view_maps_text(const ResampleDiagnostics& d);

// The growth fit of one stage: time = a (triangles x views)^exponent, least squares on
// log-log over `points` meshes (r2: coefficient of determination of that fit).
struct GrowthFit {
  std::string stage;
  int points = 0;
  double exponent = 0, r2 = 0;
  int points_large = 0;             // meshes with >= kGrowthFitMinTriangles triangles
  double exponent_large = 0, r2_large = 0;
  // The same fit against texels x views (the resampled samples' upper bound: what the
  // photographs' resolution, not the triangle count, sets for coarse meshes).
  double exponent_texels = 0, r2_texels = 0;
};
std::vector<GrowthFit> library_growth(const LibraryResult& result);

// `--json` of lfm library and lfm library merge: {"out", "meshes", "ok", "skipped", "failed",
// "shard", "shards", "growth": [{"stage", "points", "exponent", "r2", "points_large",
// "exponent_large", "r2_large", "exponent_texels", "r2_texels"}]}.
nlohmann::json library_summary_json(const LibraryResult& result, const std::filesystem::path& out);

// results.json: (de)serialization, exact (doubles round-trip).
// library_run_identity: what shards of one run share ({"meshes", "views", "size", "material",
// "max_triangles", "settings", "shards"}).
nlohmann::json library_run_identity(const LibraryResult& result);
nlohmann::json library_result_json(const LibraryResult& result);
LibraryResult library_result_from_json(const nlohmann::json& j, const std::string& file);

}  // namespace lfm
