// Vertices split where their ring's triangles share too few views (ref/resampling/README.md,
// "Rings that share few views"; ref/studies/LIBRARY.md measures it mesh by mesh).
//
// Why: a vertex-centred view map holds only the views that see every seen triangle of the
// vertex's ring (resampling.h vertex_map_views, the paper's rule). Where the ring's faces look
// in very different directions (a polyhedron's corner whose dihedral angles lie under the
// crease angle, as on the icosahedron; a thin part whose two sides share a vertex), the views
// that see all of them are a small part of those that see each one, down to one view or none,
// and the map fits none of the faces well. The crease split (ref/scene/creases.h) decides by
// the angle between normals before any view is known; this split decides by the views
// themselves, after CalcVisibility, and splits only where the sharing is poor.
//
// The rule: vertex v's ring keeps v whole when its seen triangles' common views number at
// least kRingShareFraction of the fewest views any one of them has. Otherwise v is split
// into sheets: the ring's triangles start as one sheet each, and the pairs that share an edge
// at v are joined in order of the views the two triangles share (most first; then the lower
// ring positions), each join kept only when the joined sheet's common views still number at
// least kRingShareFraction of its fewest: so each sheet is a fan of adjacent triangles whose
// views a map can share. A triangle no view sees constrains nothing and joins its neighbour
// (those pairs come last), so that it is drawn from a seen sheet's map. Triangles, their
// corners' positions, and so rasterization and the visibility, are unchanged; only the
// partition changes (split_sheets, ref/scene/creases.h).
#pragma once

#include "ref/resampling/visibility.h"
#include "ref/scene/creases.h"
#include "ref/scene/mesh.h"

namespace lfm {

// Half: a ring whose faces share fewer than half the views of its least-seen face has lost
// more than half that face's samples to the sharing. Measured on the model library (LIBRARY.md
// "Rings that share few views"): the smooth meshes' rings share 0.8-1.0 of their fewest views
// and are not split; the polyhedra's and oblong's are.
inline constexpr double kRingShareFraction = 0.5;

struct RingSplitReport {
  std::size_t rings_poor = 0;      // vertices whose whole ring fails the rule
  std::size_t vertices_split = 0;  // of those, split into more than one sheet
  std::size_t vertices_added = 0;
};

// `mesh` with the vertices whose rings share too few of `vis`'s views split (the rule above,
// fraction `share`); the identical mesh when none is. `vis` must be of this mesh's triangles.
Mesh split_unshared_rings(const Mesh& mesh, const Visibility& vis, double share = kRingShareFraction,
                          RingSplitReport* report = nullptr);

}  // namespace lfm
