// What a frame costs the rasterizer beyond its passes: the fragments that pass the depth test,
// summed over the term passes (the fragments that are textured, modulated and blended; `lfm
// sweep`'s fragments per frame). Counted from the draw list and the visible triangle of each
// pixel (plan_coverage's ids: mesh triangle indices, which are DrawList::triangles indices,
// render.h), so no frame is drawn: under depth EQUAL a term pass's fragment passes exactly
// where the pass draws the pixel's visible triangle (the GL invariance rules, FACTS.md).
// Each pass is counted from its own triangle list (raster::Pass::triangles), so a plan that
// draws a term only for some triangles (adaptive rank) is counted as drawn.
//
// Does not count: the depth pre-pass (depth LESS with writes: its passing fragments depend on
// the drawing order, including triangles later hidden), nor fragments of passes with depth
// testing off.
#pragma once

#include "raster/draw_list.h"

#include <cstdint>
#include <vector>

namespace lfm {

struct FrameStats {
  long long covered_pixels = 0;  // pixels with a visible triangle
  long long fragments = 0;       // depth-EQUAL passes' fragments that pass, summed over passes
  int term_passes = 0;           // passes with depth EQUAL
};

// `visible` holds one triangle id per pixel of the frame (-1: background), row-major; ids
// outside the draw list's triangles are refused (std::invalid_argument).
FrameStats frame_stats(const raster::DrawList& list, const std::vector<std::int32_t>& visible);

}  // namespace lfm
