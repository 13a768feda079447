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

#include "ref/resampling/view_resampling.h"
#include "ref/scene/auto_case.h"

#include <nlohmann/json_fwd.hpp>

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

// View maps of the library run: 8 x 8, fixed so that the library's tables compare like with
// like across meshes. 100 views put about 35 in each vertex's view map, a mean spacing of
// sqrt(pi / 35) = 0.3 view-map units; an 8 x 8 grid (cell 0.25) samples that as densely as a
// 16 x 16 grid samples the bunny's 95 views per map (the pipeline's own default chooses N per
// vertex, pipeline.h kProcessViewResolution).
inline constexpr int kLibraryViewResolution = 8;
// The library's figures (ref/studies/LIBRARY.md) were measured with the paper's Delaunay view
// blend; the library keeps it so that its results stay comparable run to run (the pipeline's
// default is the MLS fit, pipeline.h kProcessViewInterpolation).
inline constexpr ViewInterpolation kLibraryViewInterpolation = ViewInterpolation::delaunay;
// Size classes of the library run: S - 1 >= the longest projected edge (resampling.h); at
// 256 x 256 a 50,000-triangle mesh has edges of 1-3 pixels, and S = 4 (10 texels) holds them:
// the pipeline's smallest class, 8 (36 texels), would make 3.6 times more samples than the
// photographs resolve.
inline std::vector<int> library_size_classes() { return {4, 8, 16, 32, 64}; }
inline constexpr std::size_t kLibraryMaxTriangles = 60000;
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
  int threads = 1;
  bool progress = false;
};

struct LibraryRun {  // one setting on one mesh
  std::string method;
  int rank = 0;
  double psnr_db = 0, factor_rel_error = 0;
  int term_passes = 0;
  long long bundle_bytes = 0;
  double factor_s = 0, tile_s = 0, write_s = 0;  // times: never in library.csv / .md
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
  std::vector<LibraryRun> runs;
  double capture_s = 0, load_s = 0, visibility_s = 0, resample_s = 0;  // times
};

struct LibraryResult {
  std::vector<std::string> meshes;  // every mesh file in order (after --count)
  int views = 0, size = 0;
  std::string material;             // the material's JSON (compact text)
  std::size_t max_triangles = 0;
  std::vector<LibrarySetting> settings;
  int shard = 0, shards = 1;
  std::vector<LibraryMesh> results;  // the meshes of this shard (or all), in position order
};

// The mesh files of `folder` in the library's order (byte order of the names); throws naming
// the folder when it cannot be listed or holds no mesh.
std::vector<std::string> library_mesh_files(const std::filesystem::path& folder);

// Runs the library (or one shard of it) and writes OUT.
LibraryResult run_library(const LibraryOptions& options);

// Reads each folder's results.json, checks them (same meshes and settings, shards of one
// split, every mesh once) and writes the outputs into `out` as one run would.
LibraryResult merge_library(const std::vector<std::filesystem::path>& shard_dirs,
                            const std::filesystem::path& out);

// Writes every output of `result` into `out` (created); library_report.cpp.
void write_library_outputs(const LibraryResult& result, const std::filesystem::path& out);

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
