// Stage CalcVisibility: which images see which triangles. The seed's rule: a triangle counts
// as seen by an image only if it is fully unoccluded there. Precisely, triangle t is visible in
// view v when all of these hold:
//  1. in front: its three corners have camera depth z > kNearPlaneZ;
//  2. front-facing: (C_v - centroid) . face_normal > 0 (C_v the camera centre);
//  3. entirely inside the image: its three corners project (with the view's lens distortion)
//     into [0, W - 1] x [0, H - 1], the rectangle of pixel centres, so that bilinear lookups
//     anywhere in the triangle use pixels of this image only;
//  4. fully unoccluded, tested two ways:
//     a. depth buffer: the view is rasterized (surface_ids.h rasterize_triangle, both sides of
//        every triangle, undistorted pinhole: occlusion is a property of rays, not of the lens)
//        at kVisibilitySamples points per pixel; t must cover at least one of them, and at
//        every sample it covers the nearest surface must be t itself or lie no nearer than
//        t's depth there times (1 - kOcclusionDepthTolerance) (a tie with an edge neighbour);
//     b. exact rays (occlusion.h, a CGAL AABB tree): segments from points of t toward the camera centre —
//        its 3 corners pulled kCornerInset of the way to the centroid, and the centroid —
//        starting kRayStartOffset * (bounding-box diagonal) off t toward the camera, must hit
//        no triangle. This catches occluders thinner than the sample spacing at the corners.
//  5. with VisibilityOptions::footprint (the default; off, such a triangle is not visible in
//     that view), a triangle that covers no depth sample
//     (smaller or thinner than the sample spacing: at 128 x 128 most of a 50,000-triangle
//     mesh's) and whose projected edges are all shorter than kFootprintMaxEdgePixels
//     (VisibilityOptions::footprint_max_edge_pixels; small, not a larger triangle seen edge-on) is tested at its footprint instead of rule 4a:
//     its centroid and its 3 inset corners (rule 4b's points), each at the depth sample nearest
//     to its projection, where the nearest surface must lie no nearer than the point's own
//     depth minus kSubSampleDepthPixels pixel footprints (a neighbour, not an occluder); then
//     rule 4b as for any triangle. Its pixels are its neighbours' (the photograph holds no
//     pixel of it alone), which the bilinear lookup of its texels reads as any triangle's.
//
// Does not implement: partial visibility (a triangle is seen whole or not at all, as in the
// seed), transparency, curved edges under strong lens distortion (rule 3 tests the corners).
#pragma once

#include "ref/scene/calibration.h"
#include "ref/scene/frames.h"
#include "ref/scene/mesh.h"
#include "ref/scene/occlusion.h"

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace lfm {

// 2x2 ordered grid: a triangle must hide at least one sample per half pixel to count as
// covering, so an occluder wider than half a pixel is always found by rule 4a.
inline constexpr std::array<std::array<double, 2>, 4> kVisibilitySamples = {
    {{-0.25, -0.25}, {0.25, -0.25}, {-0.25, 0.25}, {0.25, 0.25}}};
// Rule 5's depth margin, in pixel footprints (depth / fx, the size of one pixel at that depth):
// the nearest sample lies at most sqrt(2) / 4 = 0.354 pixel from the point (samples 0.5 pixel
// apart), and a surface seen at up to 85 degrees from its normal changes depth by at most
// 0.354 tan(85 degrees) = 4.0 footprints over that distance. A nearer surface is an occluder;
// one within the margin is the triangle's neighbour, and rule 4b's rays still test the points.
inline constexpr double kSubSampleDepthPixels = 4.0;
// Rule 5 admits only a triangle whose projected edges are all shorter than this (pixels, in the
// view as rasterized for rule 4a). A triangle that covers no sample (0.5 pixel apart) while an
// edge spans 4 sample spacings or more is a sliver: a larger face seen edge-on, whose pixels are
// the silhouette's or the crease's. Measured without this limit (the views rule 5 adds, in
// 10-degree bins of the angle between the view direction and the face normal: `lfm visibility
// CASE --footprint-trace`, footprint_admitted below): on the bunny all 863 lay 80-90 degrees
// from the normal (longest projected edge 9.2 pixels, median); on the library's cases at 60
// views of 128 x 128 all of cube-meshed's 677 (4.8 pixels) and 97% of knot1's 4,464 (2.8
// pixels), meshes that lost 0.17 and 0.39 dB with them; of armadillo's 512,567, 275 reach 2
// pixels (median 0.74) (ref/resampling/README.md, "Visibility rule").
inline constexpr double kFootprintMaxEdgePixels = 2.0;
// Depths agree within this relative amount on a shared edge: both triangles interpolate the
// same two corners in double (error ~1e-15 relative); a real occluder is far in front of that.
inline constexpr double kOcclusionDepthTolerance = 1e-9;
// Corner sample points sit this fraction of the way from each corner to the centroid, so the
// ray does not start on the edge shared with a neighbour that legitimately touches it.
inline constexpr double kCornerInset = 1e-3;
// Rays start this fraction of the bounding-box diagonal toward the camera, off the triangle's
// own plane (double rounding of the start point is ~1e-16 of the model size).
inline constexpr double kRayStartOffset = 1e-7;

struct Visibility {
  int views = 0, triangles = 0;
  std::vector<std::uint8_t> visible;  // views * triangles, visible[v * triangles + t] = 0 / 1
  bool operator()(int view, int triangle) const {
    return visible[static_cast<std::size_t>(view) * triangles + triangle] != 0;
  }
  std::vector<int> triangles_per_view() const;
  std::vector<int> views_per_triangle() const;
  std::vector<int> visible_triangles(int view) const;  // sorted
  std::vector<int> views_of_triangle(int triangle) const;  // sorted
};

struct VisibilityOptions {
  int threads = 1;
  bool exact_rays = true;  // rule 4b
  bool footprint = true;  // rule 5
  // Rule 5's edge limit (kFootprintMaxEdgePixels); infinity admits slivers too, which only the
  // trace of what the limit removes asks for (lfm visibility --footprint-trace).
  double footprint_max_edge_pixels = kFootprintMaxEdgePixels;
  bool progress = false;
};

Visibility CalcVisibility(const Mesh& mesh, const VertexFrames& frames, const Calibration& calib,
                          const VisibilityOptions& options = {});

// Rule 5's trace: the (view, triangle) pairs visible in `with_rule` (CalcVisibility with
// rule 5) and not in `without_rule` (the same options, footprint off), binned by the angle
// between the view direction (from the triangle's centroid to the camera centre) and the face
// normal, with the median over the pairs of the longest projected edge (pixels, the projection
// rule 5's edge limit measures). Bins are kFootprintTraceBinDegrees wide from 0 to 90 degrees
// (rule 2 keeps the angle below 90).
inline constexpr int kFootprintTraceBinDegrees = 10;
inline constexpr int kFootprintTraceBins = 90 / kFootprintTraceBinDegrees;
struct FootprintAdmitted {
  long long pairs = 0;
  std::array<long long, kFootprintTraceBins> angle_histogram{};  // bin b: [10 b, 10 (b + 1)) degrees
  double median_longest_edge = 0;  // pixels; the mean of the middle two for an even count; 0 without pairs
};
FootprintAdmitted footprint_admitted(const Mesh& mesh, const VertexFrames& frames, const Calibration& calib,
                                     const Visibility& with_rule, const Visibility& without_rule);

// Summary for reports: per-view triangle counts and per-triangle view counts.
struct VisibilityStats {
  int min_per_view = 0, max_per_view = 0;
  double mean_per_view = 0;
  int min_per_triangle = 0, max_per_triangle = 0;
  double mean_per_triangle = 0;
  int triangles_unseen = 0;  // seen by no view: the light field has no data for them
  // histogram of views per triangle: bin i counts triangles with views in
  // [edges[i], edges[i + 1]), last bin closed.
  std::vector<int> histogram_edges, histogram_counts;
};
VisibilityStats visibility_stats(const Visibility& vis);
// `lfm visibility --json`: {"views", "triangles", "triangles_per_view": {"min", "max", "mean",
// "counts"}, "views_per_triangle": {"min", "max", "mean", "unseen", "histogram", "counts"}}.
nlohmann::json visibility_stats_json(const Visibility& vis);

}  // namespace lfm
