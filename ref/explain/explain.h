// `lfm explain`: the algorithm shown step by step for one triangle, as a self-contained web page
// of pictures made from a real run (issue 13; the seed's demonstration program, sections 3.4
// and 5: nine steps, previous / next / start, a blinking triangle on a wireframe).
//
// explain_prepare runs the real stages and keeps every intermediate result the page shows:
//   ReadCalibFile, ParseSDF, GenVerInfo   pipeline.h read_input (a case is captured first), or
//                                          a bundle's BUNDLE/capture (read_capture)
//   CalcVisibility                         on the whole mesh (occlusion needs all of it)
//   the size rule                          per triangle (resampling.h size_class_for), to choose
//                                          the default triangle
//   ResampleLF                             on the region: every triangle with a corner in the
//                                          chosen triangle's neighbourhood (below), with the
//                                          whole mesh's vertices, frames and visibility, so the
//                                          neighbourhood's textures, view maps and matrices are
//                                          bit for bit those of a whole-mesh run (the test
//                                          checks this on the cube); once vertex-centred and
//                                          once triangle-centred
//   CalcDecomp, factorization              pipeline.h factor_light_field on the region
//   TileToImage                            pipeline.h tile_light_field on the region
//   the viewer                             render.h build_draw_list, executed by raster/ pass by
//                                          pass (raster::execute on each prefix of the plan)
// The neighbourhood D is every triangle that shares a corner with the chosen triangle T: the
// triangles of T's three vertex rings, so every matrix T's rendering uses is complete. The
// region adds the rings of D's vertices, so every matrix D's rendering uses is complete too.
// A bundle's own pass plan is rendered when the page explains a bundle with its own method
// and rank; otherwise the region's bundle is, with the rest of the mesh drawn in the depth
// pre-pass only (it occludes, it is not shaded).
//
// Pictures are taken from one rig camera (a photograph, so the ground truth is the photograph
// itself, which `lfm truth CASE --camera INDEX` reproduces byte for byte): of the views that see
// all of D fully unoccluded (of T's views when none does), the one where T's projected area is
// largest, the most nearly face-on.
#pragma once

#include "raster/framebuffer.h"
#include "ref/base/image_io.h"
#include "ref/bundle/bundle.h"
#include "ref/factorization/factor_light_field.h"
#include "ref/factorization/factorization.h"
#include "ref/pipeline/pipeline.h"
#include "ref/resampling/decomposition.h"
#include "ref/resampling/visibility.h"

#include <Eigen/Core>

#include <array>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace lfm {

// Page defaults for a case (a bundle brings its own): the golden images' settings.
inline constexpr const char* kExplainMethod = "svd";
inline constexpr int kExplainRank = 3;
// A case is explained at lfm process's defaults for the views (pipeline.h): each vertex's view
// map at the resolution its views can fill (kViewResolutionAuto; `--view-res N` fixes one N for
// every map, as `lfm process --view-res N` does), and the MLS fit inside the hull (step 4 draws
// the fit with the Delaunay triangulation beside it; `--view-interp delaunay` gives the paper's
// blend, whose triangles the map's cells then come from).
inline constexpr int kExplainViewResolution = kProcessViewResolution;
inline constexpr ViewInterpolation kExplainViewInterpolation = kProcessViewInterpolation;
// Default triangle: from the largest size class that holds at least this share of the seen
// triangles (a class of a handful of outliers, like the bunny's two 64s, is not typical), the
// triangle seen by the most views (ties: the lowest index).
inline constexpr double kExplainMinClassShare = 0.01;
// Singular values drawn in step 6.
inline constexpr int kExplainSpectrum = 24;
// Worked small matrices of step 6 (cases/matrices/, `lfm factor --trace`).
inline constexpr const char* kExplainGoodMatrix = "good.txt";
inline constexpr const char* kExplainBadMatrix = "bad.txt";
// The bad matrix is worked through at K = 1 up to its full rank, at most this many.
inline constexpr int kExplainWorkedRanks = 4;
// Marks an explain output folder: only such a folder (or an empty or absent one) is replaced.
inline constexpr const char* kExplainDataFile = "explain.json";

struct ExplainOptions {
  std::string input;                   // a case file (.json), a bundle folder or a capture folder
  int triangle = -1;                   // -1: the default choice
  std::vector<int> triangles;          // more triangles, a page each (triangle-T.html), all linked
  std::string method;                  // "": the bundle's, else kExplainMethod
  int rank = 0;                        // 0: the bundle's, else kExplainRank
  std::filesystem::path capture_dir;   // case: capture here and keep it (default: a temporary
                                       // folder); bundle: its photographs (default BUNDLE/capture)
  std::filesystem::path matrices_dir;  // good.txt, bad.txt (default: matrices/ beside the case,
                                       // else the source tree's cases/matrices)
  int view_resolution = 0;             // a case: N of every view map (0: kExplainViewResolution, per vertex)
  std::string view_interpolation;      // "delaunay" | "mls" ("": kExplainViewInterpolation)
  int threads = 1;
  bool progress = false;               // a line per stage on stderr
};

// One small matrix worked through by a method (step 6).
struct WorkedMatrix {
  std::string file;                    // as given (cases/matrices/good.txt)
  Eigen::MatrixXd a;
  int rank = 1;
  factor::Factorization f;
  std::vector<factor::TraceStep> trace;
};

// One frame rendered through raster/ from the page camera (full size, row 0 = top).
struct ExplainFrame {
  std::string label;
  ImageU8 image;
};

// Triangle-centred against vertex-centred (step 7), one rendering.
struct PartitionRender {
  std::string partition;  // "vertex-centred" | "triangle-centred"
  int rank = 0;
  ImageU8 image;
  double seam_rmse = 0, interior_rmse = 0, psnr_db = 0;
  long long seam_pairs = 0, interior_pairs = 0;
};

// Steps 7 and 9 from turned cameras (the keys W S A D step through them): the page camera
// turned about T's centroid by yaw steps (about its vertical axis) and pitch steps (about its
// horizontal axis) of kTurnStepDeg, step 2's key step, with step 2's rotation, so a key turns
// these frames as it turns the wireframe. kTurnYawSteps either way and kTurnPitchSteps up and
// down: 15 directions, the page camera's frames at (0, 0) and 14 turned sets of 5 renders (the
// four partitions and the seed's formula; the final frame is the vertex-centred K one, or a
// 6th render when a bundle is explained with its own plan). More directions cost page size
// and time linearly (ref/explain/README.md, "Turning steps 7 and 9").
inline constexpr int kTurnYawSteps = 2, kTurnPitchSteps = 1;
inline constexpr double kTurnStepDeg = 10;
struct TurnedFrames {
  int yaw = 0, pitch = 0;             // in steps of kTurnStepDeg
  std::vector<ImageU8> partitions;    // as ExplainData::partitions, ExplainData::crop's size
  ImageU8 final_image, seed_form;     // the same size
};

struct ExplainData {
  // What was explained.
  std::string input, input_kind;  // "case" | "bundle" | "capture"
  std::string name, method;
  int rank = 0, view_resolution = 0;
  ViewInterpolation view_interpolation = kExplainViewInterpolation;  // the blend ResampleLF used
  std::vector<int> sizes;
  PipelineInput in;               // whole mesh, frames, calibration, capture folder
  Visibility vis;                 // whole mesh
  std::vector<double> longest_edge_px;  // per triangle, over the views that see it (size rule)
  std::vector<int> size_class;          // per triangle
  std::vector<std::pair<std::string, double>> stage_seconds;

  // The pages of one run (--triangles): this one's file, and every page's (triangle, file),
  // empty for a run of one triangle.
  std::string page_file = "index.html";
  std::vector<std::pair<int, std::string>> pages;

  // The choice.
  int triangle = 0;
  bool default_triangle = true;
  std::string why;                // one sentence: why this triangle
  int corner = 0, vertex = 0;     // the matrix shown: vertex `vertex` = corner `corner` of T
  int texel = 0, texel_i = 0, texel_j = 0;
  int camera = 0;                 // the page camera (a rig view)
  bool camera_sees_neighbourhood = true;
  std::vector<int> neighbourhood, region;  // D and the region (whole-mesh triangle indices)

  // ResampleLF on the region: triangle i of these light fields is region[i].
  ResampledLightField lf, lf_tri;
  int sub_triangle = 0;           // T in lf
  LightFieldMatrix matrix;        // F_vertex
  int row = 0, column = 0;        // highlighted: T's texel, the page camera's view-map cell
  LightFieldFactors factors;      // vertex-centred, method and rank of the page
  std::array<Eigen::VectorXd, 3> spectrum;              // top singular values per channel
  std::array<std::vector<factor::TraceStep>, 3> trace;  // the page method on F_vertex
  std::vector<WorkedMatrix> worked;

  // Rendering (step 9) and partitions (step 7).
  Bundle bundle;                  // the bundle whose pass plan is rendered
  bool bundle_is_input = false;
  std::vector<ExplainFrame> passes;        // the framebuffer after each pass of the plan
  ImageU8 truth;                  // the page camera's photograph
  ImageU8 largest_photo;          // the photograph of T's largest view (step 3)
  ImageU8 seed_form;              // g1 + sum of the products (the seed's formula)
  std::vector<std::uint8_t> mask; // per pixel (row 0 = top): D is visible there
  double psnr_final = 0, psnr_seed = 0;
  int max_seed_diff = 0;
  double mean_seed_diff = 0;
  std::vector<PartitionRender> partitions;
  std::array<int, 4> crop{0, 0, 0, 0};  // x, y, width, height in the page camera
  std::vector<TurnedFrames> turned;     // every direction but (0, 0), yaw-major

  // The page's factorization module (ref/explain/wasm/factor_module.h: the program passes it;
  // empty: the page says its step 6 grid cannot factorize).
  std::string_view factor_module;

  int sub_of(int full_triangle) const;  // -1 when outside the region
  const TriangleTexture& texture() const { return lf.textures[sub_triangle]; }
  // N of the shown vertex's view map: its own under a per-vertex resolution, else view_resolution.
  int map_resolution() const { return lf.view_maps[vertex].resolution; }
};

// Runs the stages (above). Throws std::runtime_error with what is missing and how to make it
// (a damaged or old bundle, a bundle without its capture, a missing matrix file).
ExplainData explain_prepare(const ExplainOptions& options);

// The same for the page's triangle and then each of options.triangles (one capture, one
// CalcVisibility): the first is the index page's, the others triangle-T.html's.
std::vector<ExplainData> explain_prepare_all(const ExplainOptions& options);

// Writes DIR/index.html, DIR/explain.json (the numbers the pictures show) and DIR/img/*.png,
// replacing DIR whole (Temporary): DIR must be absent, empty or an earlier explain folder.
void write_explain_page(const ExplainData& data, const std::filesystem::path& dir);
// Every page of explain_prepare_all into one folder: the first as above, each other as
// DIR/triangle-T.html, DIR/triangle-T.json and DIR/img/triangle-T/*.png.
void write_explain_pages(const std::vector<ExplainData>& pages, const std::filesystem::path& dir);

// Writes DIR/index.html saying why no page could be made (never a blank page), under the same
// rule for DIR; returns false when DIR may not be written.
bool write_explain_error_page(const std::string& message, const std::filesystem::path& dir);

// Refuses (throws naming DIR) a folder that is not absent, empty or an explain folder.
void check_explain_out(const std::filesystem::path& dir);

}  // namespace lfm
