// Stage ResampleLF: the photographs resampled onto normalized triangles (the surface half) and
// each vertex ring's views onto its view map (the view half, view_resampling.h). The result,
// ResampledLightField, is everything the vertex-centred matrices (decomposition.h) are made of.
// LFM paper (Chen et al. 2002), section 3.3 "Data resampling".
//
// Normalized triangle (texel layout). Every triangle is resampled onto a right isosceles
// triangle of S x S texels. Texel (i, j) (column i, row j, 0-based) belongs to the triangle when
//   i >= 0, j >= 0, i + j <= S - 1          (edges included: S (S + 1) / 2 texels)
// and its centre is the surface point with barycentric weights (for corners 0, 1, 2 of the
// mesh triangle, in the mesh's order)
//   w0 = (S - 1 - i - j) / (S - 1),   w1 = i / (S - 1),   w2 = j / (S - 1).
// So corner 0 is texel (0, 0), corner 1 texel (S - 1, 0), corner 2 texel (0, S - 1); texels on
// the hypotenuse i + j = S - 1 lie on edge 1-2. These weights are the hat functions of the
// three vertices at the texel (each 1 at its own corner, 0 on the opposite edge, summing to 1),
// so every texel, edges included, has well-defined hat weights, and S texels lie on every edge
// (shared edges are sampled at the same surface points by both triangles when S agrees).
// Texels are stored in row-major order of that triangle:
//   index(i, j) = j * S - j * (j - 1) / 2 + i        (row j starts after rows 0..j-1)
// Two such triangles fill an S x (S + 1) texel rectangle exactly (the second rotated by 180
// degrees), which is how a tiling stage can pack them.
//
// Size class rule. For each view that sees the triangle (visibility.h) its three corners are
// projected (lens distortion included) and the longest projected edge, in pixels, is measured;
// the largest over the views is L, and the view that attains it is the triangle's largest view.
// S is the smallest size class with S - 1 >= L (neighbouring texels along every edge at most one
// pixel apart in the view that sees the triangle largest, so no view's detail is lost), or the
// largest class when none is big enough. A triangle seen by no view gets the smallest class and
// no samples.
//
// Sampling. For each view that sees the triangle, each texel centre's surface point is projected
// with CameraView::project (the calibration's model, distortion included) and the photograph is
// sampled bilinearly between the four nearest pixel centres (pixel (x, y) centred at (x, y));
// coordinates are clamped to the rectangle of pixel centres [0, W - 1] x [0, H - 1] (visibility
// already puts the corners there; only a distorted edge can bulge past it by a fraction of a
// pixel). Photographs with 1 channel are read as grey (R = G = B); channels past the third
// (alpha) are ignored. Values are the photographs' encoded values (image_io.h), as floats.
//
// Views are processed one at a time (one photograph in memory per thread), and each sample is
// written to its own place, so the result is byte-identical whatever the thread count.
//
// Does not implement: partially visible triangles, image-space prefiltering (a view in which the
// triangle is much smaller than S texels is point-sampled bilinearly, as the original did),
// colour calibration between photographs.
#pragma once

#include "ref/base/image_io.h"
#include "ref/resampling/view_resampling.h"
#include "ref/resampling/visibility.h"
#include "ref/scene/calibration.h"
#include "ref/scene/frames.h"
#include "ref/scene/mesh.h"

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace lfm {

// Colour channels of every resampled texture and matrix (R, G, B).
inline constexpr int kLightFieldChannels = 3;
// Largest size class accepted: 1024 x 1024 texels per triangle is already more than a
// photograph's pixels for any triangle a scanner produces.
inline constexpr int kMaxSizeClass = 1024;

inline std::vector<int> default_size_classes() { return {8, 16, 32, 64}; }

// How the light field is partitioned into matrices (decomposition.h).
enum class Partition { vertex_centred = 0, triangle_centred = 1 };

// Texel layout of the normalized triangle (see the header comment).
inline int texel_count(int size) { return size * (size + 1) / 2; }
inline int texel_index(int i, int j, int size) { return j * size - j * (j - 1) / 2 + i; }
std::array<int, 2> texel_coords(int index, int size);  // (i, j) of a texel index
// Hat weights (barycentric weights for corners 0, 1, 2) of texel (i, j).
std::array<double, 3> texel_hat_weights(int i, int j, int size);

// Validates a size-class set (ascending, distinct, each in [2, kMaxSizeClass]); throws
// std::invalid_argument saying what is wrong.
void check_size_classes(const std::vector<int>& sizes);
// The size class rule above for a longest projected edge of `longest_edge_px` pixels.
int size_class_for(double longest_edge_px, const std::vector<int>& sizes);

struct ResampleOptions {
  std::vector<int> sizes = default_size_classes();
  int view_resolution = kDefaultViewResolution;  // or kViewResolutionAuto: per owner
  ViewInterpolation view_interpolation = ViewInterpolation::delaunay;  // inside the hull
  Partition partition = Partition::vertex_centred;
  bool footprint_visibility = true;  // VisibilityOptions::footprint (visibility.h rule 5)
  int threads = 1;
  bool progress = false;  // stderr, one line per 10% of the views
};

// One triangle's resampled textures: samples[((slot * texels) + texel) * 3 + channel] is the
// value seen by view views[slot] at that texel.
struct TriangleTexture {
  int size = 0;                 // S (texel_count(size) texels)
  int largest_view = -1;        // the view that sets the size class (-1: seen by none)
  double longest_edge_px = 0;   // L of the size class rule
  std::vector<int> views;       // views that see the triangle, ascending
  std::vector<float> samples;
  int texels() const { return texel_count(size); }
  const float* texture(int slot) const {
    return samples.data() + static_cast<std::size_t>(slot) * texels() * kLightFieldChannels;
  }
  int slot_of(int view) const;  // -1 when the view does not see the triangle
};

struct ResampleDiagnostics {
  int views = 0, triangles = 0, vertices = 0;
  int triangles_unseen = 0;                  // no view: no samples
  std::vector<int> size_class_counts;        // triangles per size class (same order as sizes)
  std::size_t texels = 0;                    // sum of texel counts over triangles
  std::size_t samples = 0;                   // texel samples taken (texels x views, per texel)
  // View maps by fallback (index: ViewMapFallback value); maps are per vertex (vertex-centred)
  // or per triangle (triangle-centred).
  std::array<int, kViewMapFallbackCount> fallback_counts{};  // indexed by ViewMapFallback
  int fallbacks(ViewMapFallback f) const { return fallback_counts[static_cast<int>(f)]; }
  int duplicate_views = 0;
  // Maps per resolution: index 0 kSingleViewResolution, then kViewResolutions in order.
  std::array<int, 1 + kViewResolutions.size()> resolution_counts{};
  double views_per_map_mean = 0;
  int views_per_map_min = 0, views_per_map_max = 0;
  double texture_seconds = 0, view_map_seconds = 0;
};

// The output of ResampleLF.
struct ResampledLightField {
  Partition partition = Partition::vertex_centred;
  int views = 0;                          // photographs in the calibration
  int view_resolution = 0;                // N, or kViewResolutionAuto: each map's own (ViewMap)
  ViewInterpolation view_interpolation = ViewInterpolation::delaunay;
  std::vector<int> sizes;                 // the size-class set used
  Mesh mesh;                              // as resampled (positions and corner order)
  std::vector<std::vector<int>> rings;    // per vertex: its triangles, ascending
  std::vector<TriangleTexture> textures;  // per triangle
  // Per vertex (vertex-centred) or per triangle (triangle-centred): the matrix owners.
  std::vector<ViewMap> view_maps;
  float value_min = 0, value_max = 0;     // range of every sample (all photographs' pixels)
  ResampleDiagnostics diag;
};

// A photograph as the resampling reads it: its float values, or its 8-bit values (`bytes`, when
// set), which each bilinear tap converts with kByteValueScale (ref/base/image_io.h), giving the
// floats read_image gives for its file, without a float copy of the image (3 MB per view of
// 512 x 512, made and faulted in again by every chunk of the pipeline that reads the view).
struct Photograph {
  Photograph() = default;
  Photograph(Image v) : values(std::move(v)) {}  // NOLINT: implicit, a source may return an Image
  Photograph(std::shared_ptr<const ImageU8> b) : bytes(std::move(b)) {}  // NOLINT
  Image values;
  std::shared_ptr<const ImageU8> bytes;
};

// Loads photograph `view` (called once per view, possibly from several threads at once).
using ImageSource = std::function<Photograph(int view)>;

// The triangles of each vertex, ascending.
std::vector<std::vector<int>> vertex_rings(const Mesh& mesh);

// The views of vertex v's map: those that see every *seen* triangle of v's ring, ascending
// (README "Surface no view saw"). An unseen triangle (no views) is left out of the
// intersection: with it, one unseen ring triangle would empty the map and the seen triangles
// around it would lose v's share of their light field. Empty when every ring triangle is
// unseen. Reads lf.rings and lf.textures[].views.
std::vector<int> vertex_map_views(const ResampledLightField& lf, int vertex);

// View-map point of a view seen from `origin` in the frame (x, y, z): the unit direction to the
// camera centre, its (x, y) components.
Eigen::Vector2d view_map_point(const Eigen::Vector3d& origin, const Eigen::Vector3d& camera_center,
                               const Eigen::Vector3d& x_axis, const Eigen::Vector3d& y_axis);

// Bilinear lookup of channel values (clamped to the rectangle of pixel centres).
std::array<float, 3> sample_bilinear(const Image& image, double u, double v);

// Resamples the light field. Vertex-centred: vertex v's view map holds vertex_map_views(v), at
// directions from the vertex, in the vertex frame (frames.h).
// Triangle-centred: triangle t's holds the views that see t, at directions from its centroid,
// in the frame of its face normal (tangent rule of frames.h with the mesh's reference axis).
// Throws std::runtime_error naming the view on an image whose size differs from its
// calibration record, and std::invalid_argument on bad options or mismatched inputs.
ResampledLightField ResampleLF(const Mesh& mesh, const VertexFrames& frames,
                               const Calibration& calib, const Visibility& vis,
                               const ImageSource& images, const ResampleOptions& options = {});

// ResampleLF in two steps, so that a caller can hold the samples of only some triangles at a
// time (the pipeline's streaming, ref/pipeline/pipeline.h): ResampleLayout is everything but
// the samples and the value range (the textures' views, size classes, view maps and
// diagnostics; every sample vector empty); ResampleTextures then fills the samples of the
// triangles with wanted[t] != 0 (leaving the others as they are). With every_view it reads
// every view, checks its size and pixels and sets the value range; without, it reads only the
// views that see a wanted triangle and leaves the range (and the checks) to an earlier call
// with every_view, on the same images. The samples of a triangle are the same bits whichever set it is filled
// with: each comes from its own view and texel alone. ResampleLF is the layout, then every
// triangle's textures.
ResampledLightField ResampleLayout(const Mesh& mesh, const VertexFrames& frames,
                                   const Calibration& calib, const Visibility& vis,
                                   const ResampleOptions& options = {});
void ResampleTextures(ResampledLightField& lf, const Calibration& calib, const Visibility& vis,
                      const ImageSource& images, const std::vector<char>& wanted,
                      const ResampleOptions& options = {}, bool every_view = true);

}  // namespace lfm
