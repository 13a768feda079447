// The surface-id z-buffer shared by the scanner (which surface point a photograph's pixel
// sample sees) and CalcVisibility (is a triangle the nearest surface everywhere it covers):
// both need the same coverage rule, so it exists once, here.
//
// Projection: the calibration's undistorted pinhole (distortion is ignored: occlusion is a
// property of rays, not of the lens). Rasterization: double precision, perspective-correct
// depth, inclusive edges (a sample on a shared edge is covered by both triangles and the depth
// test picks one, so closed surfaces have no cracks), nearest surface wins, ties to the lower
// triangle index.
//
// Does not implement: clipping (a triangle with a vertex behind the near plane covers nothing;
// cameras stay outside the object, as a scanner's do), lens distortion, anti-aliasing (the
// caller chooses the sample offsets).
#pragma once

#include "ref/scene/calibration.h"
#include "ref/scene/mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace lfm {

// Vertices closer to the camera plane than this (camera z, mesh units) keep their triangle out
// of the z-buffer: a projection through the camera centre is undefined. Cameras must stay
// outside the object, as a scanner's do.
inline constexpr double kNearPlaneZ = 1e-9;
// The z-buffer of one view at arbitrary sample offsets: sample s of pixel (x, y) lies at
// (x + offset[s][0], y + offset[s][1]) in pixel coordinates (centre at integers).
struct SurfaceIdBuffer {
  int width = 0, height = 0, samples = 0;
  std::vector<std::int32_t> triangle;  // -1: no surface
  std::vector<double> depth;           // camera z of the nearest surface
  std::size_t index(int x, int y, int s) const {
    return (static_cast<std::size_t>(y) * width + x) * samples + s;
  }
};

// A vertex in pixel coordinates (undistorted pinhole) with its camera depth.
struct ScreenVertex {
  double u = 0, v = 0, z = 0;
  bool in_front = false;  // z > kNearPlaneZ
};
std::vector<ScreenVertex> project_vertices(const Mesh& mesh, const CameraView& view);

// The coverage rule shared by the scanner and visibility: calls f(x, y, s, z) for each sample
// (x + offsets[s]) inside the triangle (inclusive edges, either winding), with z its
// perspective-correct camera depth. Triangles with a vertex behind the near plane, or of zero
// projected area, cover nothing.
template <class F>
void rasterize_triangle(const ScreenVertex& a, const ScreenVertex& b, const ScreenVertex& c,
                        int width, int height, std::span<const std::array<double, 2>> offsets,
                        F&& f) {
  if (!a.in_front || !b.in_front || !c.in_front) return;
  double area = (b.u - a.u) * (c.v - a.v) - (b.v - a.v) * (c.u - a.u);
  if (area == 0 || !(std::abs(area) < 1e300)) return;
  const double sign = area > 0 ? 1.0 : -1.0;
  area *= sign;
  double omin = 0, omax = 0;
  for (const auto& o : offsets) {
    omin = std::min({omin, o[0], o[1]});
    omax = std::max({omax, o[0], o[1]});
  }
  const double umin = std::min({a.u, b.u, c.u}), umax = std::max({a.u, b.u, c.u});
  const double vmin = std::min({a.v, b.v, c.v}), vmax = std::max({a.v, b.v, c.v});
  if (umax < -1 || vmax < -1 || umin > width || vmin > height) return;
  // Clamped in double before the conversion: a vertex just past the near plane can project
  // far outside the int range.
  const int x0 = static_cast<int>(std::max(0.0, std::ceil(umin - omax)));
  const int x1 = static_cast<int>(std::min(width - 1.0, std::floor(umax - omin)));
  const int y0 = static_cast<int>(std::max(0.0, std::ceil(vmin - omax)));
  const int y1 = static_cast<int>(std::min(height - 1.0, std::floor(vmax - omin)));
  const double iza = 1 / a.z, izb = 1 / b.z, izc = 1 / c.z;
  const int ns = static_cast<int>(offsets.size());
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x)
      for (int s = 0; s < ns; ++s) {
        const double px = x + offsets[s][0], py = y + offsets[s][1];
        // Edge functions (Pineda 1988): twice the signed areas opposite each corner.
        const double wa = sign * ((c.u - b.u) * (py - b.v) - (c.v - b.v) * (px - b.u));
        const double wb = sign * ((a.u - c.u) * (py - c.v) - (a.v - c.v) * (px - c.u));
        const double wc = sign * ((b.u - a.u) * (py - a.v) - (b.v - a.v) * (px - a.u));
        if (wa < 0 || wb < 0 || wc < 0) continue;
        // 1/z is affine in screen space (perspective-correct depth).
        f(x, y, s, area / (wa * iza + wb * izb + wc * izc));
      }
}

// Rasterizes every triangle (both sides) of `mesh` for `view` (distortion ignored: callers
// that need distorted cameras use it in undistorted normalized space). Inclusive edges: a
// sample on a shared edge is covered by both triangles and the depth test picks one, so
// closed surfaces have no cracks.
SurfaceIdBuffer render_surface_ids(const Mesh& mesh, const CameraView& view,
                                   std::span<const std::array<double, 2>> offsets);
// The same into `buf`, reusing its memory (a fresh 12 MB buffer per view costs more in page
// faults than the rasterization itself).
void render_surface_ids(const Mesh& mesh, const CameraView& view,
                        std::span<const std::array<double, 2>> offsets, SurfaceIdBuffer& buf);

}  // namespace lfm
