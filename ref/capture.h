// The emulated scanner (`lfm capture`) and ground truth (`lfm truth`).
//
// A case (case.h) names a mesh, an analytic material (material.h) and a camera rig. Capture
// renders one photograph per rig camera and writes a folder that the pipeline reads exactly as
// it reads a real capture:
//   DIR/mesh.obj          the mesh as ParseSDF cleaned it (write_obj: %.17g, exact)
//   DIR/images/view_NNNN.png   8-bit sRGB RGB photographs, NNNN = camera index, 4+ digits
//   DIR/calibration.txt   one record per image (calibration.h), image names "images/view_NNNN.png"
// calibration.txt is written last: a folder that has it holds a complete capture. Every file is
// written atomically. Other files already in DIR are left alone.
//
// Camera model of the scanner: the calibration's pinhole (calibration.h) with zero distortion.
// Scanner cameras never distort (a real capture's calibration may; every other stage honours
// it); render_view refuses a distorted camera rather than render it wrongly.
//
// Rendering (render_view): per pixel, kSupersamplePattern's 4 samples (rotated grid) are each
// found on the surface by a z-buffer rasterizer (render_surface_ids: double precision,
// perspective-correct, nearest surface wins, ties to the lower triangle index), then shaded
// analytically at that exact surface point with the exact direction to the camera centre:
// shading normal = normalized barycentric blend of the vertex normals (GenVerInfo), flipped with
// the face when the camera sees the back side. The 4 linear radiances are averaged (box filter),
// encoded with sRGB and rounded to 8 bits. Each pixel depends on nothing but the scene and the
// camera, so images are byte-identical whatever the thread count.
//
// Rig placement (rig_cameras): Fibonacci spiral (Gonzalez 2010, "Measurement of areas on a
// sphere using Fibonacci and latitude-longitude lattices"): camera i of N sits at
//   z_i = 1 - (2i + 1) / N (sphere) or 1 - (i + 0.5) / N (hemisphere around `up`),
//   phi_i = i * pi * (3 - sqrt 5),  direction = sqrt(1 - z^2) (cos phi e1 + sin phi e2) + z up
// with e1 = the rig's X axis projected perpendicular to up (frames.h tangent rule), e2 = up x e1;
// each camera looks at the target from `distance`, image up along `up`.
#pragma once

#include "ref/calibration.h"
#include "ref/case.h"
#include "ref/frames.h"
#include "ref/image_io.h"
#include "ref/material.h"
#include "ref/mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace lfm {

class OcclusionTester;  // visibility.h

// Rotated-grid supersampling (4 samples, offsets from the pixel centre in pixels): the
// standard RGSS pattern, which resolves near-horizontal and near-vertical edges in 4 levels.
inline constexpr std::array<std::array<double, 2>, 4> kSupersamplePattern = {{
    {0.125, -0.375}, {0.375, 0.125}, {-0.125, 0.375}, {-0.375, -0.125}}};
// Vertices closer to the camera plane than this (camera z, mesh units) keep their triangle out
// of the z-buffer: a projection through the camera centre is undefined. Cameras must stay
// outside the object, as a scanner's do.
inline constexpr double kNearPlaneZ = 1e-9;
// Shadow rays start this fraction of the bounding-box diagonal off the surface, on the light's
// side: enough to clear double rounding of the surface point (~1e-16 relative), small enough
// not to skip real occluders.
inline constexpr double kShadowRayOffset = 1e-7;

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

// Everything a render needs, prepared once per case.
struct Scene {
  Mesh mesh;
  VertexFrames frames;
  Material material;
  Eigen::Vector3d background = Eigen::Vector3d::Zero();
  std::shared_ptr<const OcclusionTester> shadows;  // set when material.self_shadowing
  double shadow_offset = 0;                        // kShadowRayOffset * bounding-box diagonal
};
Scene make_scene(const Case& c);

// sRGB-encoded RGB in [0, 1], double, row 0 = top (before quantization).
struct EncodedImage {
  int width = 0, height = 0;
  std::vector<double> rgb;
  ImageU8 to_u8() const;   // round(v * 255): the bytes the scanner writes
  Image to_float() const;  // for EXR ground truth
};
EncodedImage render_view(const Scene& scene, const CameraView& view);

// The rig's cameras, with image names "images/view_NNNN.png".
std::vector<CameraView> rig_cameras(const Case& c, const Mesh& mesh);
// A camera by render-camera name, or by rig index (decimal). Throws listing the names.
CameraView find_camera(const Case& c, const Mesh& mesh, const std::string& name_or_index);

struct CaptureStats {
  int views = 0;
  double seconds = 0;
};
// Renders all rig views and writes DIR as described above. threads >= 1.
CaptureStats capture(const Case& c, const std::string& out_dir, int threads,
                     bool progress = false);

// Writes the ground-truth image of `view`: 8-bit sRGB for PNG/BMP/JPEG..., encoded floats for
// EXR/TIFF (image_io.h).
void write_truth(const Scene& scene, const CameraView& view, const std::string& path);

}  // namespace lfm
