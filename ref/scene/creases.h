// Vertices split along creases, so that each smooth sheet of the surface owns its own vertex
// ring, normal, frame and so view map (ref/studies/LIBRARY.md, "Sharp edges").
//
// Why: a vertex-centred view map is one function of the view direction in the vertex's frame
// for every triangle of its ring. Across a sharp edge the ring's faces see the same direction
// at very different angles to their normals, and only the few views that see every face of
// the ring whole enter the map (a tetrahedron's corner: the views inside a narrow cone), so
// the map fits none of them well. Splitting the vertex gives each sheet its own map.
//
// The rule: an edge shared by two triangles is a crease when the angle between their unit face
// normals exceeds kCreaseAngleDegrees (the normals compared with the edge's orientation: where
// the two triangles run the edge the same way, one is flipped first). At each vertex, the
// triangles of its ring that are joined through non-crease edges at the vertex form one
// sheet; a vertex with k > 1 sheets becomes k vertices at the same position: the sheet with the
// lowest triangle index keeps the vertex's index, the others get new indices appended after
// all the mesh's vertices, in vertex order and then sheet order. A crease that ends at a vertex
// (one crease edge in its fan) does not split it. Triangles, their order and their corners'
// positions are unchanged, so rasterization and visibility are unchanged; only the partition
// (rings, frames, view maps, the bundle's owners) changes.
#pragma once

#include "ref/scene/mesh.h"

#include <cstddef>
#include <functional>
#include <vector>

namespace lfm {

// The usual auto-smooth angles are 30-60 degrees (Blender's Auto Smooth default 30, Unity's
// model importer smoothing angle 60). The larger one is taken, so that fewer vertices of
// scanned, curved surfaces are split: it still splits the cube's (90), the octahedron's (70.5)
// and the tetrahedron's (109.5) edges.
inline constexpr double kCreaseAngleDegrees = 60.0;

struct CreaseReport {
  std::size_t crease_edges = 0;     // edges whose normals differ by more than the angle
  std::size_t vertices_split = 0;   // vertices with more than one sheet
  std::size_t vertices_added = 0;   // new vertices (sheets beyond the first)
};

// The mechanism under split_creases and split_unshared_rings (ref/resampling/ring_split.h): each
// vertex v with at least two ring triangles is handed its ring (the triangles containing v,
// ascending) and a label per ring triangle, all 0; the labeller gives triangles of one sheet
// one label. The sheet whose lowest triangle is lowest keeps v's index; every other sheet gets
// a new vertex at v's position, appended after all the mesh's vertices in vertex order and then
// in order of the sheets' lowest triangles. Triangles and their corners' positions are
// unchanged. The report's vertices_split and vertices_added count the splits (its crease_edges
// is kept as passed in).
using SheetLabeller = std::function<void(int vertex, const std::vector<int>& ring, std::vector<int>& label)>;
Mesh split_sheets(const Mesh& mesh, const SheetLabeller& sheets, CreaseReport* report = nullptr);

// `mesh` with its vertices split along the creases above `angle_deg` (see the rule above);
// the identical mesh when nothing is split.
Mesh split_creases(const Mesh& mesh, double angle_deg = kCreaseAngleDegrees, CreaseReport* report = nullptr);

// The edges a crease angle of `lo_deg` splits and one of `hi_deg` does not (`lfm library
// edges`): among the edges shared by exactly two triangles with non-zero normals, those whose
// normals (compared as split_creases compares them) lie more than lo_deg and at most hi_deg
// apart. An icosahedron's 30 edges lie 41.8 degrees apart: between 40 and 60, all 30.
struct EdgeAngleCount {
  std::size_t edges = 0;      // distinct edges of the mesh
  std::size_t two_faced = 0;  // shared by exactly two triangles, both normals non-zero
  std::size_t between = 0;    // of those, in (lo_deg, hi_deg]
};
EdgeAngleCount count_edges_between(const Mesh& mesh, double lo_deg, double hi_deg);

}  // namespace lfm
