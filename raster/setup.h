// Triangle setup: clipping in homogeneous space, the viewport transform, and what coverage
// and interpolation need per primitive (snapped edge functions or softpipe's scanline edges,
// the pass-independent depth and 1/w planes). Runs once per triangle per frame: positions
// are shared by all passes, so every pass rasterizes the same primitives (GL spec appendix
// A, rule 2: the same fragments in every pass).
//
// One draw-list triangle becomes zero or more primitives: zero when it is clipped away, has
// zero area, or has a non-finite coordinate (dropped, as GL drops such triangles); several
// when clipping cuts it into a polygon. Vertices created by clipping are kept as recipes
// (out + t * (in - out) of two earlier vertices of the same triangle), so every pass can
// interpolate its own per-corner attributes at them exactly as the modelled hardware does.
#pragma once

#include "raster/draw_list.h"
#include "raster/profile.h"

#include <array>
#include <cstdint>
#include <vector>

namespace lfm::raster {

// One edge function E(X, Y) = a * X + b * Y + c over subpixel coordinates, positive inside.
// `bias` is 0 for an edge whose pixels on the line belong to the triangle (fill rule) and 1
// otherwise, so a sample is inside exactly when E >= bias.
struct EdgeFunction {
  std::int64_t a = 0, b = 0, c = 0;
  std::int64_t bias = 0;
};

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

struct SetupResult {
  std::vector<Primitive> primitives;
  // primitives of draw-list triangle t are [first[t], first[t + 1]).
  std::vector<std::uint32_t> first;
  std::vector<ClipRecipe> recipes;
  std::size_t dropped_nonfinite = 0, dropped_zero_area = 0, dropped_clipped = 0;
};

SetupResult setup_triangles(const DrawList& list, const Profile& profile);

// Sample point of pixel index `p` on the subpixel grid.
inline std::int64_t sample_point(const Profile& profile, int p) {
  return (static_cast<std::int64_t>(p) << profile.subpixel_bits) +
         static_cast<std::int64_t>(profile.pixel_centre *
                                   static_cast<float>(1 << profile.subpixel_bits));
}

inline std::int64_t edge_value(const EdgeFunction& e, std::int64_t X, std::int64_t Y) {
  return e.a * X + e.b * Y + e.c;
}

}  // namespace lfm::raster
