// The viewer: a bundle (bundle.h) and a camera become the draw list of one frame (the pass
// plan made concrete), which raster/ executes under a profile; or the same decomposition
// evaluated in ideal float (--float) for accuracy studies.
//
// Clip-space positions (per vertex, computed in double, rounded once to float). With the
// camera's pinhole (calibration.h: X_cam = R X + t, pixel centres at integer (u, v), v down)
// and OpenGL's window convention (pixel centres at +0.5, y up), a point X_cam = (X, Y, Z) goes to
//   x_clip = (2 / W) (fx X + skew Y + (cx + 0.5) Z) - Z
//   y_clip = Z - (2 / H) (fy Y + (cy + 0.5) Z)
//   z_clip = ((f + n) Z - 2 f n) / (f - n)
//   w_clip = Z
// so that window (x, y) = (u + 0.5, H - 0.5 - v). n and f bracket the mesh: over the mesh's
// vertices, n = (1 - kDepthMargin) min Z and f = (1 + kDepthMargin) max Z (n is raised to
// kMinNearFraction f when min Z is not positive: vertices behind the camera are clipped).
//
// Texture coordinates, per pass and triangle corner (double, rounded once to float):
//  unit 0, the surface atlas (W_s x H_s), triangle t, slot j, block origin (bx, by), size S:
//    corner 0: ((bx + 0.5) / W_s, (by + 0.5) / H_s)      texel (0, 0)'s centre
//    corner 1: ((bx + S - 0.5) / W_s, (by + 0.5) / H_s)  texel (S - 1, 0)
//    corner 2: ((bx + 0.5) / W_s, (by + S - 0.5) / H_s)  texel (0, S - 1)
//  unit 1, the view atlas (W_v x H_v), owner o of the slot with frame (x_o, y_o) and tile
//  origin (tx, ty), corner c at vertex position P_c, camera centre C:
//    d = (C - P_c) / |C - P_c|,   x = d . x_o,   y = d . y_o
//    (s, t) = ((tx + 1 + (x + 1) N / 2) / W_v, (ty + 1 + (y + 1) N / 2) / H_v)
//  so that the view direction of cell (i, j)'s centre lands on the centre of tile texel
//  (1 + i, 1 + j). The view direction is the one at each corner, in the slot owner's frame
//  (LFM paper, section 4); the rasterizer interpolates it across the triangle.
// Textures are bilinear, clamp-to-edge; every pass is MODULATE of unit 0 by unit 1 with the
// term's RGB_SCALE, depth EQUAL without writes; the depth pass draws a 1x1 black texture with
// no blending and depth LESS with writes. Triangles are drawn in mesh order in every pass.
// Framebuffer cleared to the bundle's background (alpha 0) and depth 1.
#pragma once

#include "raster/draw_list.h"
#include "raster/execute.h"
#include "raster/framebuffer.h"
#include "raster/profile.h"
#include "ref/base/image_io.h"
#include "ref/bundle/bundle.h"
#include "ref/resampling/resampling.h"

#include <filesystem>
#include <string>
#include <vector>

namespace lfm {

// Depth range margin around the mesh (relative): keeps the nearest and farthest vertex away
// from the clip planes so that no visible triangle is clipped by them.
inline constexpr double kDepthMargin = 0.01;
// Lower bound of n relative to f when the camera is inside the mesh's depth range.
inline constexpr double kMinNearFraction = 1e-4;
// Pixels whose centre lies within this distance (in pixels) of a visible triangle edge may be
// covered differently by two correct rasterizers: vertices snapped to 8 subpixel bits move by
// at most 1/512 pixel per axis (1/256 in both), and float vertex transforms differ by far less
// at the sizes we render; 1/64 is four times that bound.
inline constexpr double kCoverageAmbiguityPx = 1.0 / 64;
// Subpixel precision assumed of an implementation under test unless told otherwise: 8 bits,
// as D3D11 requires and llvmpipe uses (FACTS.md). Vulkan requires only 4
// (VkPhysicalDeviceLimits::subPixelPrecisionBits; SwiftShader, under Chromium's WebGL, has 4).
inline constexpr int kDefaultSubpixelBits = 8;
// The coarsest subpixel precision a conformant implementation may declare: OpenGL ES 3.0
// (table 6.35, SUBPIXEL_BITS) and Vulkan (VkPhysicalDeviceLimits::subPixelPrecisionBits)
// require at least 4. Chromium builds SwiftShader with exactly 4
// (SWIFTSHADER_LEGACY_PRECISION=true in its BUILD.gn: src/Vulkan/VkConfig.hpp
// SUBPIXEL_PRECISION_BITS = 4, else 8); the page reads it back as gl.SUBPIXEL_BITS.
inline constexpr int kMinSubpixelBits = 4;
// The same rule for an implementation that snaps vertices to 2^-bits pixel: four times its
// snapping step (1/64 at 8 bits, kCoverageAmbiguityPx; 1/4 at 4 bits).
inline double coverage_ambiguity_px(int subpixel_bits) {
  const int bits = subpixel_bits < 0 ? 0 : subpixel_bits > 16 ? 16 : subpixel_bits;
  return 4.0 / static_cast<double>(1u << bits);
}

// Deliberately broken variants of the renderer, for testing checkers (`lfm render --fault`).
enum class RenderFault {
  none,
  drop_pass,           // the first term pass is left out
  swap_term_textures,  // the first passes of terms 0 and 1 exchange their view textures
  add_for_subtract,    // FUNC_ADD where the plan says FUNC_REVERSE_SUBTRACT (the equation never set)
  half_pixel_offset,   // every vertex shifted by half a pixel in x and y
  mirror_view_map,     // view-map x coordinate mirrored (x -> -x)
  slot_rect_off_by_one, // slot 0's surface block of every triangle read one texel to the right
  // BC1 decode faults (a compressed bundle only; ref/render/bc1_faults.h): the EXT decode with
  bc1_thirds_rounding,  // the 1/3 and 2/3 colours rounded to the other neighbouring integer
  bc1_no_three_colour,  // the 3-colour mode ignored (every block decoded with 4 colours)
  bc1_blocks_transposed // block (bx, by) read from block (by, bx) of the transposed grid
};
std::string_view to_string(RenderFault f);
RenderFault parse_fault(std::string_view s);  // throws listing the names
const std::vector<RenderFault>& all_faults();  // every fault but none

struct DepthRange {
  double near = 0, far = 0;
};
DepthRange depth_range(const Mesh& mesh, const CameraView& camera);
raster::ClipPosition clip_position(const CameraView& camera, const DepthRange& range,
                                   const Eigen::Vector3d& world);

// The frame's draw list. Throws std::invalid_argument when the fault needs what the bundle
// lacks (swap_term_textures: two terms; add_for_subtract: a subtractive pass).
// `width`/`height` 0: the camera's size; otherwise the camera's intrinsics are scaled.
raster::DrawList build_draw_list(const Bundle& bundle, const CameraView& camera,
                                 RenderFault fault = RenderFault::none);

// A camera resized to width x height (focal lengths and principal point scaled so that the
// image covers the same field of view).
CameraView resize_camera(const CameraView& camera, int width, int height);

// One frame under a profile.
ImageU8 render_frame(const Bundle& bundle, const CameraView& camera, const raster::Profile& profile,
                     RenderFault fault = RenderFault::none, int threads = 0,
                     std::vector<ImageU8>* after_each_pass = nullptr);
// The frames render_frame's after_each_pass collected, as DIR/pass_NNN.png (DIR created):
// `lfm render --dump-passes`.
void write_pass_images(const std::filesystem::path& dir, const std::vector<ImageU8>& passes);

// The ideal: the same coverage as the exact profile (the visible triangle per pixel centre),
// perspective-correct barycentrics in double, bilinear lookups in the float atlases
// (Atlas::values, read with load_float), products summed with their signs and RGB_SCALEs
// without quantization or clamping. RGB float, top row first; background pixels get the
// bundle's background. Throws std::invalid_argument when the bundle has no float values.
Image render_float(const Bundle& bundle, const CameraView& camera, int threads = 0);

// The budget's ceiling (`lfm eval`): the resampled light field itself, drawn with no
// factorization. Exactly render_float's evaluation of a bundle whose factors reproduced every
// light-field matrix (rank = columns): per pixel, the same coverage and perspective-correct
// barycentrics; per slot, the matrix entries bilinearly interpolated at the same surface
// texel (with the tiling's block fill rule, tiling.h block_texel_source) and the same view-map
// point (the tile's border rule, view_tile_sources), entries made as decomposition.h makes
// them (hat weight times the cell's blend of views). `geometry` is any bundle tiled from
// `lf` (its frames, sizes and tiles); its factors are not read. Throws std::invalid_argument
// when the bundle was not made from `lf` or the samples were released.
Image render_light_field(const Bundle& geometry, const ResampledLightField& lf,
                         const CameraView& camera, int threads = 0);

// What a checker needs to know about a frame of the plan (compare/plan_tolerance.h makes
// verify.h's ToleranceMap from it). Row 0 = top.
struct PlanCoverage {
  int width = 0, height = 0;
  std::vector<std::int32_t> triangle;    // visible triangle per pixel (-1: background)
  std::vector<std::uint16_t> passes;     // term passes that drew the pixel (0: background)
  std::vector<std::uint8_t> ambiguous;   // centre within kCoverageAmbiguityPx of a visible edge
};
// `subpixel_bits` is the vertex snapping precision of the implementation being checked: its
// edges may sit up to about half a snapping step away from ours, so pixels within
// coverage_ambiguity_px(subpixel_bits) of a visible edge are ambiguous.
// Besides, for subpixel_bits below kDefaultSubpixelBits, every pixel whose visible triangle
// differs between our rasterization and coarser_rasterizations(subpixel_bits) is ambiguous
// (such a rasterizer may show there a triangle hidden or absent in ours, or the background).
PlanCoverage plan_coverage(const Bundle& bundle, const CameraView& camera, int threads = 0,
                           int subpixel_bits = kDefaultSubpixelBits);

// The exact profile as an implementation with `subpixel_bits` (< the exact profile's 8; at
// least kMinSubpixelBits) would rasterize: vertices snapped to that precision, depth planes
// through the snapped vertices, under each fill rule GL allows (top_left, bottom_left: the
// spec requires only that exactly one of two triangles sharing an edge draws a centre on it).
// Empty for 8 bits or more. compare/plan_tolerance.h renders the frame under each of them.
std::vector<raster::Profile> coarser_rasterizations(int subpixel_bits);

}  // namespace lfm
