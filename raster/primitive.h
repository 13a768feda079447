// The primitive: one clipped, viewport-transformed piece of a draw-list triangle, as triangle
// setup (setup.h) leaves it for coverage (rasterize.h) and interpolation (interpolate.h): its
// snapped edge functions, softpipe's scanline edges, its float window positions, the
// pass-independent planes, and the recipes of the vertices clipping created.
//
// Implements: these types and the edge function's evaluation. Does not implement: computing
// them (setup.cpp). interpolate.h reads primitives through this header rather than setup.h,
// so setup.cpp can use interpolate.h without an include cycle.
#pragma once

#include <array>
#include <cstdint>

namespace lfm::raster {

// One edge function E(X, Y) = a * X + b * Y + c over subpixel coordinates, positive inside.
// `bias` is 0 for an edge whose pixels on the line belong to the triangle (fill rule) and 1
// otherwise, so a sample is inside exactly when E >= bias.
struct EdgeFunction {
  std::int64_t a = 0, b = 0, c = 0;
  std::int64_t bias = 0;
};

inline std::int64_t edge_value(const EdgeFunction& e, std::int64_t X, std::int64_t Y) {
  return e.a * X + e.b * Y + e.c;
}

// A vertex created by clipping: out + t * (in - out), in clip space and for every attribute.
// `out` and `in` number the triangle's vertices: 0..2 its corners, 3.. earlier recipes.
struct ClipRecipe {
  std::uint16_t out = 0, in = 0;
  float t = 0;    // the parameter as Mesa's clipper computes it (ClipModel::mesa_float)
  double td = 0;  // the parameter in double (ClipModel::guard_band_double)
};

// A plane a(x, y) = a0 + dadx * x + dady * y over pixel indices (centre folded into a0).
struct Plane {
  float a0 = 0, dadx = 0, dady = 0;
};

// One edge of softpipe's scanline setup (sp_setup.c struct edge).
struct ScanEdge {
  float dx = 0, dy = 0, dxdy = 0, sx = 0, sy = 0;
  int lines = 0;
};

// One primitive, everything its coverage and interpolation models need.
struct Primitive {
  std::uint32_t triangle = 0;     // index into DrawList::triangles
  std::uint32_t recipe_base = 0;  // SetupResult::recipes index of this triangle's vertex 3
  std::array<std::uint16_t, 3> vertex{};  // the triangle's vertices, in setup order
  // Window coordinates (float, as the modelled hardware computes them) and 1 / w_clip.
  std::array<float, 3> xw{}, yw{}, zw{}, oow{};

  // Coverage::edge_functions: snapped positions, counter-clockwise in window space (y up).
  std::array<std::int64_t, 3> X{}, Y{};
  std::int64_t area2 = 0;              // twice the area in subpixel units squared, > 0
  std::array<EdgeFunction, 3> edge{};  // edge[i] is opposite corner i (from i+1 to i+2)

  // Interpolation::exact_double: corner weights relative to the draw-list triangle.
  std::array<std::array<double, 3>, 3> corner_weight{};

  // Plane interpolation (llvmpipe, softpipe): the pass-independent planes, and the constants
  // from which each pass's attribute planes are set up (see interpolate.h).
  Plane z_plane, w_plane;
  float k[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  std::array<std::uint8_t, 3> sorted{0, 1, 2};  // softpipe: vertices ordered by y

  // Coverage::scanline_float: softpipe's three edges, emaj the long one.
  ScanEdge emaj, ebot, etop;
  bool emaj_left = false;

  // Pixel bounding box, inclusive, clamped to the framebuffer (and viewport, when the clip
  // model leaves x and y to a scissor).
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
};

}  // namespace lfm::raster
