// The emulated scanner (`lfm capture`) and ground truth (`lfm truth`).
//
// A case (case.h) names a mesh, an analytic material (material.h) and a camera rig. Capture
// renders one photograph per rig camera and writes a folder that the pipeline reads exactly as
// it reads a real capture:
//   DIR/mesh.obj          the mesh as ParseSDF cleaned it (write_obj: %.17g, exact)
//   DIR/images/view_NNNN.png   8-bit sRGB RGB photographs, NNNN = camera index, 4+ digits
//   DIR/calibration.txt   one record per image (calibration.h), image names "images/view_NNNN.png"
// calibration.txt is written last: a folder that has it holds a complete capture. Every file is
// written atomically. Other files already in DIR are left alone. A real capture folder may name
// its photographs freely (calibration.txt names them) and its one mesh mesh.obj, mesh.off,
// mesh.ply or anything ending .obj/.off/.ply (pipeline.h capture_mesh_file).
//
// Camera model of the scanner: the calibration's pinhole (calibration.h) with zero distortion.
// Scanner cameras never distort (a real capture's calibration may; every other stage honours
// it); render_view refuses a distorted camera rather than render it wrongly.
//
// Rendering (render_view): per pixel, kSupersamplePattern's 4 samples (or the pixel centre
// alone, PixelSampling::centre) (rotated grid) are each
// found on the surface by a z-buffer rasterizer (surface_ids.h render_surface_ids: double precision,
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

#include "ref/base/image_io.h"
#include "ref/scene/calibration.h"
#include "ref/scene/case.h"
#include "ref/scene/frames.h"
#include "ref/scene/material.h"
#include "ref/scene/mesh.h"
#include "ref/scene/occlusion.h"
#include "ref/scene/surface_ids.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace lfm {

// Rotated-grid supersampling (4 samples, offsets from the pixel centre in pixels): the
// standard RGSS pattern, which resolves near-horizontal and near-vertical edges in 4 levels.
inline constexpr std::array<std::array<double, 2>, 4> kSupersamplePattern = {{
    {0.125, -0.375}, {0.375, 0.125}, {-0.125, 0.375}, {-0.375, -0.125}}};
// One sample at the pixel centre: the like-for-like ground truth of a frame that point-samples
// coverage and shading at pixel centres, as the rasterizer does (PixelSampling::centre).
inline constexpr std::array<std::array<double, 2>, 1> kPixelCentrePattern = {{{0.0, 0.0}}};
// Shadow rays start this fraction of the bounding-box diagonal off the surface, on the light's
// side: enough to clear double rounding of the surface point (~1e-16 relative), small enough
// not to skip real occluders.
inline constexpr double kShadowRayOffset = 1e-7;

// Everything a render needs, prepared once per case.
struct Scene {
  Mesh mesh;
  VertexFrames frames;
  Material material;
  Eigen::Vector3d background = Eigen::Vector3d::Zero();
  std::shared_ptr<const OcclusionTester> shadows;  // set when material.self_shadowing
  double shadow_offset = 0;                        // kShadowRayOffset * bounding-box diagonal
};
Scene make_scene(const Case& c, MeshReport* mesh_report = nullptr);

// How render_view samples a pixel: the scanner's photographs average kSupersamplePattern
// (antialiased silhouettes, as a camera's pixel integrates); `centre` takes the one sample at
// the pixel centre, which is how the renderer's frame samples, so that a frame and its truth
// compare like with like at silhouettes (`lfm eval`'s like-for-like truth).
enum class PixelSampling { supersampled, centre };

// sRGB-encoded RGB in [0, 1], double, row 0 = top (before quantization).
struct EncodedImage {
  int width = 0, height = 0;
  std::vector<double> rgb;
  int samples = 0;                    // samples per pixel
  std::vector<std::uint8_t> coverage; // per pixel: samples that hit the surface (0..samples)
  ImageU8 to_u8() const;   // round(v * 255): the bytes the scanner writes
  Image to_float() const;  // for EXR ground truth
};
EncodedImage render_view(const Scene& scene, const CameraView& view,
                         PixelSampling sampling = PixelSampling::supersampled);

// The rig's cameras, with image names "images/view_NNNN.png".
std::vector<CameraView> rig_cameras(const Case& c, const Mesh& mesh);
// A camera by render-camera name, or by rig index (decimal). Throws listing the names.
CameraView find_camera(const Case& c, const Mesh& mesh, const std::string& name_or_index);
// Every camera of the case, rig and render cameras, made once: throws naming the case file and
// the first camera that is no usable camera (calibration.h look_at_problem), so that a run
// fails before any work rather than at its end.
void check_case_cameras(const Case& c, const Mesh& mesh);

struct CaptureStats {
  int views = 0;
  double seconds = 0;
};
// Renders all rig views and writes DIR as described above. threads >= 1.
CaptureStats capture(const Case& c, const std::string& out_dir, int threads,
                     bool progress = false);
// The same for a scene already made from `c` (make_scene), so that a caller that goes on with
// the scene's mesh and frames (pipeline.h read_input) computes them once. With `photographs`,
// each view's 8-bit image (the bytes of its PNG) is also kept there, indexed by view, so that
// the resampling that follows need not decode the PNGs it was just given.
CaptureStats capture(const Scene& scene, const Case& c, const std::string& out_dir, int threads,
                     bool progress = false, std::vector<ImageU8>* photographs = nullptr);

// Writes the ground-truth image of `view`: 8-bit sRGB for PNG/BMP/JPEG..., encoded floats for
// EXR/TIFF (image_io.h).
void write_truth(const Scene& scene, const CameraView& view, const std::string& path,
                 PixelSampling sampling = PixelSampling::supersampled);

}  // namespace lfm
