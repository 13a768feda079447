// The pipeline benchmarks (`lfm bench capture|resample|process|render`): each runs stages of
// ref/pipeline on a case in a temporary folder (removed afterwards, also on failure) and
// returns the `--json` object the README documents; the CLI prints it or a table of it.
// Captures are timed only by `bench capture` (elsewhere they stand for the photographs a real
// scan provides). Speed lives here, never in tests.
#pragma once

#include "raster/draw_list.h"
#include "ref/pipeline/pipeline.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace lfm::bench {

struct CaptureBenchOptions {
  std::string case_file;
  int threads = 1;
  std::string out;  // capture folder to keep; empty: a temporary one
  bool progress = false;
};
// {"case", "views", "triangles", "width", "height", "threads", "capture_s", "visibility_s",
//  "peak_mb", "mean_views_per_triangle", "mean_triangles_per_view"}
nlohmann::json run_capture_bench(const CaptureBenchOptions& options);

struct ResampleBenchOptions {
  std::string case_file;
  int threads = 1;
  bool subdivided = true;  // also the midpoint-subdivided mesh
  std::vector<int> sizes;  // size classes (resampling.h default_size_classes when empty)
  int view_resolution = 0; // 0: resampling.h kDefaultViewResolution
  ViewInterpolation view_interpolation = ViewInterpolation::delaunay;
  bool progress = false;
};
// {"bench": "resample", "case", "threads", "view_resolution", "view_interpolation", "sizes", "resample_s",
//  "peak_mb", "runs": [per mesh: "mesh", "triangles", "vertices", "views", "triangle_views",
//  "texels", "samples", "size_class_counts", "fallbacks", "visibility_s", "resample_s",
//  "texture_s", "view_map_s", "decomp_s", "matrix_entries_per_channel",
//  "resample_ns_per_triangle_view", "resample_ns_per_sample", "peak_mb"]}
nlohmann::json run_resample_bench(const ResampleBenchOptions& options);

// `lfm bench process`: every stage on `case_file` with `options`, into a temporary folder:
// {"bench": "process", "case", "threads", "bundle": bundle.h bundle_summary_json, "peak_mb",
//  and pipeline.h stage_times_json's fields}.
nlohmann::json run_process_bench(const std::string& case_file, const ProcessOptions& options);

struct RenderBenchOptions {
  std::string bundle;      // a bundle folder; empty: process case_file (svd, rank) first
  std::string case_file;
  int rank = kProcessRank;
  std::string camera = "front";
  int width = 1024, height = 1024;
  std::string profile = "exact";
  int frames = 5;
  int threads = 0;         // raster/ threads (0: all)
  int process_threads = 1; // pipeline threads when processing the case
};
struct RenderBench {
  raster::DrawList list;  // the frame that was timed
  double ours_s = 0;      // median over the frames
  // {"bench": "render", "width", "height", "profile", "triangles", "passes",
  //  "covered_pixels", "frames", "ours_s"}
  nlohmann::json result;
};
RenderBench run_render_bench(const RenderBenchOptions& options);

}  // namespace lfm::bench
