// Rasterization: which pixels of a band a primitive covers, for each Coverage model, visited in
// scanline order (rows by increasing y, each row by increasing x), the order in which every
// pass of both executors sees them.
//
// edge_functions (exact, llvmpipe): a pixel is covered when its sample point (sample_point)
//   is inside all three snapped integer edge functions, E >= bias (setup.h builds them with
//   the profile's fill rule). The visitor gets the three unbiased edge values there, which
//   exact interpolation and depth read.
// scanline_float (softpipe): the spans of sp_setup.c subtriangle() between the long edge and
//   each of the two others, in float; the visitor gets no edge values (nullptr).
//
// Implements: coverage only, clipped to the primitive's bounding box and rows [row0, row1].
// Does not implement: setup (setup.h), depth or attributes (interpolate.h), or what is done
// with a covered pixel (the visitor).
#pragma once

#include "raster/primitive.h"
#include "raster/profile.h"
#include "raster/setup.h"

#include <algorithm>
#include <cstdint>

namespace lfm::raster {

// Visits every pixel of `prim` in rows [row0, row1] that its coverage model covers, in
// scanline order, with the three unbiased edge values there (edge_functions only).
// rasterize for Coverage::edge_functions (the edge values are never null).
template <typename Visit>
void rasterize_edges(const Profile& profile, const Primitive& prim, int row0, int row1, Visit&& visit) {
  const int y0 = std::max(prim.y0, row0), y1 = std::min(prim.y1, row1);
  if (y0 > y1) return;
  const std::int64_t one = std::int64_t{1} << profile.subpixel_bits;  // one pixel in subpixels
  const std::int64_t X0 = sample_point(profile, prim.x0);
  std::int64_t step[3];
  for (int i = 0; i < 3; ++i) step[i] = prim.edge[i].a * one;
  const std::int64_t width = prim.x1 - prim.x0;  // the last column's offset from x0
  for (int py = y0; py <= y1; ++py) {
    const std::int64_t Y = sample_point(profile, py);
    std::int64_t e[3];
    for (int i = 0; i < 3; ++i) e[i] = edge_value(prim.edge[i], X0, Y);
    // A row's covered pixels are one run (the inside of three half-planes is convex). Its
    // first column is the least n >= 0 with e[i] + n * step[i] >= bias for every edge whose
    // value grows along the row (an exact integer division each); from there the row is
    // stepped as before and ends at the first pixel outside, where an edge whose value falls
    // along the row has dropped below its bias (or at once if a flat one is outside). The
    // visited pixels and their edge values are those of stepping the whole bounding box.
    std::int64_t first = 0;
    for (int i = 0; i < 3; ++i) {
      const std::int64_t need = prim.edge[i].bias - e[i];
      if (step[i] > 0 && need > 0) first = std::max(first, (need + step[i] - 1) / step[i]);
    }
    if (first > width) continue;
    for (int i = 0; i < 3; ++i) e[i] += first * step[i];
    for (int px = prim.x0 + static_cast<int>(first); px <= prim.x1; ++px) {
      if (!(e[0] >= prim.edge[0].bias && e[1] >= prim.edge[1].bias && e[2] >= prim.edge[2].bias)) break;
      visit(px, py, e);
      for (int i = 0; i < 3; ++i) e[i] += step[i];
    }
  }
}

template <typename Visit>
void rasterize(const Profile& profile, const Primitive& prim, int row0, int row1, Visit&& visit) {
  if (profile.coverage == Coverage::edge_functions) {
    rasterize_edges(profile, prim, row0, row1, visit);
    return;
  }
  const int y0 = std::max(prim.y0, row0), y1 = std::min(prim.y1, row1);
  if (y0 > y1) return;
  // softpipe sp_setup.c subtriangle(): the lower part between emaj and ebot, then the upper
  // part between emaj (its start advanced by the lower part's lines) and etop.
  const int sy1 = static_cast<int>(prim.ebot.sy);
  const int sy2 = static_cast<int>(prim.etop.sy);
  const float emaj_sx2 = prim.emaj.sx + static_cast<float>(prim.ebot.lines) * prim.emaj.dxdy;
  for (int py = y0; py <= y1; ++py) {
    const ScanEdge* other;
    float maj_sx;
    int y;
    if (py - sy1 < prim.ebot.lines && py >= sy1) {
      other = &prim.ebot;
      maj_sx = prim.emaj.sx;
      y = py - sy1;
    } else if (py >= sy2 && py - sy2 < prim.etop.lines) {
      other = &prim.etop;
      maj_sx = emaj_sx2;
      y = py - sy2;
    } else {
      continue;
    }
    const float fy = static_cast<float>(y);
    const float maj_x = maj_sx + fy * prim.emaj.dxdy;
    const float other_x = other->sx + fy * other->dxdy;
    const float lx = prim.emaj_left ? maj_x : other_x;
    const float rx = prim.emaj_left ? other_x : maj_x;
    auto to_int = [](float v) {  // C's (int) truncation, kept in range
      return static_cast<int>(std::clamp(v, -1e9f, 1e9f));
    };
    const int left = std::max(to_int(lx), prim.x0);
    const int right = std::min(to_int(rx), prim.x1 + 1);
    for (int px = left; px < right; ++px) visit(px, py, nullptr);
  }
}

}  // namespace lfm::raster
