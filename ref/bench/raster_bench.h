// `lfm bench raster`: the exact rasterizer's fused and plain executors on the LFM-like frame
// (raster_frames.h), the median of timed frames after one warm-up each. The GL drivers' times
// on the same list are added by the caller (ref/gl/gl_bench.h), which this folder cannot reach.
#pragma once

#include "raster/draw_list.h"

#include <nlohmann/json.hpp>

#include <string>

namespace lfm::bench {

struct RasterBenchOptions {
  int size = 1024;
  int triangles = 3674;  // the Stanford bunny's count (FACTS.md orientation figures)
  int passes = 9;
  int frames = 5;
  int threads = 0;       // 0: all
  std::string profile = "exact";
};

struct RasterBench {
  raster::DrawList list;  // the frame that was timed
  // {"size", "triangles", "passes", "frames", "profile", "fused_s", "plain_s",
  //  "fused_equals_plain", "covered_pixels"}
  nlohmann::json result;
  double fused_s = 0;
  bool fused_equals_plain = false;
};
RasterBench run_raster_bench(const RasterBenchOptions& options);

}  // namespace lfm::bench
