// Stage ParseSDF: read a triangle mesh (the scanned geometry) and clean it by documented
// rules, so every later stage sees an indexed triangle list with finite coordinates, no
// zero-area triangles and no vertex that no triangle uses.
//
// Formats: Wavefront OBJ (tinyobjloader; only `v` and `f` matter, normals and texture
// coordinates in the file are ignored), OFF / COFF, PLY (ASCII or binary) and STL through
// CGAL's polygon-soup readers. The format is chosen by the file extension (case-insensitive).
//
// Cleaning rules, applied in this order (each one counted in MeshReport):
//  1. Out-of-range or negative vertex index in a face: error (file, face, index).
//  2. Polygons with more than 3 corners: fan-triangulated from their first corner
//     (exact for the convex quads and polygons that scanners and OFF files hold; a non-convex
//     polygon may give overlapping triangles, reported as faces_triangulated). Faces with
//     fewer than 3 corners are dropped (reported).
//  3. Non-finite (NaN / Inf) coordinate on a vertex a face uses: error (file, vertex,
//     coordinate). On an unused vertex it is dropped by rule 6.
//  4. Duplicate vertices: vertices with bit-identical coordinates are merged into the first
//     one (scanners and OBJ exporters split vertices at texture seams; the light field is
//     partitioned per vertex ring, so a seam must not cut a ring).
//  5. Degenerate triangles: a triangle with a repeated corner, or whose area is at most
//     kDegenerateAreaRelative * (bounding-box diagonal)^2, is removed (it has no normal
//     and covers no texel). Exact duplicates of an earlier triangle (same corners, any
//     rotation or orientation) are removed too (reported as duplicate_triangles).
//  6. Unreferenced vertices are removed; the order of the remaining vertices is kept.
//  7. Non-manifold edges (used by more than 2 triangles), inconsistently oriented edges
//     (two triangles traversing it in the same direction) and open boundaries (edges used
//     once) are kept and only reported: vertex-centred partitioning works on them.
//  8. A mesh with no triangle left is an error.
//
// Orientation: a triangle's front side is the one from which its corners appear
// counter-clockwise (right-hand rule: face normal = (b - a) x (c - a)). The file's orientation
// is kept; nothing is re-oriented.
//
// Does not implement: texture coordinates, per-vertex colours, repair of self-intersections,
// re-orientation of inconsistently oriented meshes, hole filling.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace lfm {

// Areas at or below this fraction of the squared bounding-box diagonal count as zero: a
// triangle 1e-14 of the model's size squared is below double rounding of its coordinates
// (relative epsilon 2.2e-16 times the coordinate magnitude, squared into an area ~1e-16..1e-14),
// so its normal is noise.
inline constexpr double kDegenerateAreaRelative = 1e-14;

struct Mesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;  // counter-clockwise seen from the front
};

struct MeshReport {
  std::string file;
  std::size_t input_vertices = 0;
  std::size_t input_faces = 0;               // polygons in the file
  std::size_t faces_triangulated = 0;        // polygons with more than 3 corners
  std::size_t faces_dropped_too_few_corners = 0;
  std::size_t lines_not_understood = 0;       // OBJ lines that are no OBJ statement (ignored)
  std::size_t duplicate_vertices_merged = 0;
  std::size_t degenerate_triangles_removed = 0;
  std::size_t duplicate_triangles_removed = 0;
  std::size_t unreferenced_vertices_removed = 0;
  std::size_t non_manifold_edges = 0;         // edges used by more than 2 triangles
  std::size_t inconsistent_orientation_edges = 0;
  std::size_t boundary_edges = 0;             // edges used by exactly 1 triangle
  std::size_t vertices = 0, triangles = 0;    // after cleaning
  std::vector<std::string> notes;             // first few concrete examples, human readable

  // One-paragraph human-readable summary (what was repaired, what was only reported).
  std::string summary() const;
  // Parts of the file that were dropped or ignored (not repairs of geometry): a reader that
  // goes on should tell the user, with warnings() as the text ("" when there are none).
  std::string warnings() const;
};

// Reads `path` and applies the cleaning rules above. Throws std::runtime_error naming the
// file, the element (vertex / face number, 0-based, and the line where the format has lines)
// and what is wrong.
Mesh ParseSDF(const std::string& path, MeshReport* report = nullptr);

// Applies rules 1..8 to an in-memory polygon soup (`file` only names it in messages).
Mesh clean_polygon_soup(const std::vector<Eigen::Vector3d>& points,
                        const std::vector<std::vector<long long>>& polygons,
                        const std::string& file, MeshReport* report = nullptr);

// Writes `mesh` as OBJ (`v x y z` with %.17g, so ParseSDF reads back the identical mesh;
// `f a b c` 1-based). Atomic: a temporary name, then rename.
void write_obj(const Mesh& mesh, const std::string& path);

// Edge statistics of a triangle list (rule 7), usable on any mesh.
struct EdgeStats {
  std::size_t boundary = 0, non_manifold = 0, inconsistent = 0;
};
EdgeStats edge_stats(const Mesh& mesh);

// Axis-aligned bounding box.
struct Bounds {
  Eigen::Vector3d lo, hi;
  Eigen::Vector3d center() const { return 0.5 * (lo + hi); }
  double diagonal() const { return (hi - lo).norm(); }
};
Bounds bounds(const Mesh& mesh);

// A deterministic midpoint subdivision (each triangle into 4; edge midpoints shared, numbered
// after the original vertices in order of first appearance), for the linear-cost benchmark.
Mesh subdivide_midpoint(const Mesh& mesh);

}  // namespace lfm
