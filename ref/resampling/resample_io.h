// Files of the resampling stage, and the pipeline up to it (capture folder -> resampled light
// field). Every file is written to a temporary name and renamed when complete.
//
// A resampling output folder (`lfm resample ... --out DIR`):
//   DIR/resampled.lfr       the ResampledLightField (format below): everything every matrix is
//                           assembled from; always written.
//   DIR/diagnostics.json    counts and fallbacks (ref/resampling/README.md); always written.
//   DIR/textures/tri_NNNNN.lfmat          --keep-intermediate: triangle NNNNN's textures
//   DIR/matrices/vertex_NNNNN.lfmat       --keep-intermediate, vertex-centred: F_v
//   DIR/matrices/triangle_NNNNN.lfmat     --keep-intermediate, triangle-centred
// NNNNN is the 0-based index, zero-padded to 5 digits (more digits when needed). A folder with
// resampled.lfr, diagnostics.json and, when diagnostics.json says "intermediate": true, every
// .lfmat file is complete (diagnostics.json is written last).
//
// Both binary formats start with a text header, one "key value..." line each, ended by the
// line "end"; the binary payload follows immediately, little-endian (i32 = int32, f32 = IEEE
// binary32, f64 = binary64), no padding.
//
// resampled.lfr header lines, in this order:
//   lfm-resampled 1|2              (2: view interpolation mls; 1: delaunay)
//   partition vertex-centred|triangle-centred
//   views V
//   view_resolution N|auto         (auto: each map's own, view_resampling.h)
//   view_interpolation mls         (version 2 only)
//   vertices NV
//   triangles NT
//   sizes S1 S2 ...                (ascending)
//   channels 3
//   value_range MIN MAX            (%.9g: float bits round-trip)
//   end
// payload: NV x (f64 x, y, z); NT x (i32 a, b, c);
//   NT x triangle record: i32 size, i32 largest_view, f64 longest_edge_px, i32 n,
//       i32 views[n], f32 samples[n * texel_count(size) * 3]   (resampling.h order)
//   M x view map (M = NV vertex-centred, NT triangle-centred): i32 fallback (ViewMapFallback
//       value), i32 resolution, i32 duplicate_views, i32 cells_inside_hull,
//       i32 cells_outside_hull, [version 2: i32 cells_mls], i32 n, i32 views[n],
//       f64 points[2 n] (x, y per view), i32 m, i32 cells[m], m x blend:
//       version 1: (i32 slot0, slot1, slot2, f64 w0, w1, w2);
//       version 2: (i32 k, i32 slots[k], f64 weights[k]), k = 3 or kMlsNeighbours
//
// .lfmat header lines, in this order:
//   lfm-matrix 1
//   kind vertex-centred|triangle-centred|texture
//   owner O                        (vertex or triangle index)
//   rows R
//   columns C
//   channels 3
//   resolution N                   (view-map N; 0 for kind texture)
//   end
// payload: R x (i32 triangle, i32 texel, f32 hat)   the row map (decomposition.h)
//          C x i32                                   the column map: view-map cell index
//                                                    (kind texture: view index)
//          3 x (C x R f32)                           channel R, G, B, each column-major
// Kind texture holds one triangle's resampled textures: row k = texel k (hat 1), column s =
// the view views[s], value = that view's sample.
#pragma once

#include "ref/resampling/decomposition.h"
#include "ref/resampling/resampling.h"
#include "ref/scene/calibration.h"

#include <Eigen/Core>

#include <filesystem>
#include <string>

namespace lfm {

inline constexpr const char* kResampledFile = "resampled.lfr";
inline constexpr const char* kDiagnosticsFile = "diagnostics.json";

// The largest counts a .lfr or .lfmat header may claim (issue 30). Every count is checked
// against these and against the bytes the rest of the file holds before any buffer is sized,
// so a damaged header is refused with the file and the field named, never allocated.
// A mesh's vertices or triangles in resampled.lfr: 64 times the bunny's 69,451 triangles is
// more than any case here; 2^26 also keeps every byte count below 2^63.
inline constexpr long long kMaxResampledElements = 1LL << 26;
// The rows of an .lfmat: texels of one vertex ring or triangle (at most kMaxSizeClass^2 per
// triangle, a few dozen triangles per ring).
inline constexpr long long kMaxMatrixRows = 1LL << 30;
// Its columns: view-map cells (at most 32 x 32) or, for kind texture, views (kMaxCameras).
inline constexpr long long kMaxMatrixColumns = kMaxCameras;

void write_resampled(const ResampledLightField& lf, const std::filesystem::path& path);
// Validates everything a consumer relies on (counts, indices, slots, finite values) and throws
// std::runtime_error naming the file, the section and the element otherwise.
ResampledLightField read_resampled(const std::filesystem::path& path);

enum class MatrixFileKind { vertex_centred, triangle_centred, texture };
void write_light_field_matrix(const LightFieldMatrix& m, MatrixFileKind kind,
                              const std::filesystem::path& path);
LightFieldMatrix read_light_field_matrix(const std::filesystem::path& path,
                                         MatrixFileKind* kind = nullptr);
// Triangle t's textures as a kind-texture matrix.
LightFieldMatrix texture_matrix(const ResampledLightField& lf, int triangle);

// True when the file starts with the .lfmat header line.
bool is_light_field_matrix_file(const std::filesystem::path& path);
// For `lfm factor FILE [--channel C]`: a .lfmat file's channel C as doubles, or a text matrix
// (matrix_io.h; then C must be 0).
Eigen::MatrixXd read_matrix_for_factor(const std::filesystem::path& path, int channel = 0);

std::string matrix_file_name(Partition p, int owner);   // "matrices/vertex_00012.lfmat"
std::string texture_file_name(int triangle);            // "textures/tri_00012.lfmat"

// Bytes the --keep-intermediate files would take (refused above kMaxIntermediateBytes).
std::size_t intermediate_bytes(const ResampledLightField& lf);
// 8 GB: more than this machine's disk should take for a debugging aid; lower --view-res or use
// a smaller case.
inline constexpr std::size_t kMaxIntermediateBytes = std::size_t{8} << 30;

// The diagnostics.json object (deterministic: no timings).
std::string diagnostics_json(const ResampledLightField& lf, bool intermediate);

// Writes DIR as described above.
void write_resample_outputs(const ResampledLightField& lf, const std::filesystem::path& dir,
                            bool keep_intermediate, int threads);

}  // namespace lfm
