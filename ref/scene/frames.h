// Stage GenVerInfo: face normals, area-weighted vertex normals, and one local frame per vertex
// (x, y, z = normal). The frames define the view-map coordinates: a view direction d at
// vertex v maps to (d . x_v, d . y_v), a point of the unit disk (LFM paper, section 3.2).
//
// The tangent rule (x axis). A tangent field on a closed surface must have a singular point
// (hairy-ball theorem), so some neighbouring frames must turn sharply somewhere; this rule
// puts that in as few places as possible and makes every frame a continuous function of its
// normal everywhere else:
//   x_v = normalize(a - (a . n_v) n_v)   (the reference axis a projected into the tangent plane)
//   y_v = n_v x x_v                      (right-handed: x x y = z)
// a is one of the world axes +X, +Y, +Z, chosen once per mesh: the one that the fewest vertex
// normals lie within kFramePoleCos of (ties: X before Y before Z), so the two singular normals
// n = +a and n = -a fall where the mesh has the fewest vertices. At a vertex whose normal is
// within kFramePoleProjection of +-a (the projection is numerically meaningless there), the
// next axis (X->Y->Z->X) is projected instead. Neighbouring frames then differ by a rotation
// about the normal that is small wherever the normals are far from +-a.
//
// Vertex normal: sum over the vertex's triangles of (area * unit face normal), normalized
// (the area-weighted rule, Max 1999 compares it with the alternatives). Where that sum
// vanishes (a sheet folded onto itself at the vertex) the normal of the vertex's largest
// triangle is used.
#pragma once

#include "ref/scene/mesh.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace lfm {

// Normals within this cosine of the reference axis count against choosing it: 0.99 is a
// cone of about 8 degrees, where the projected tangent turns by more than 8x the normal's turn.
inline constexpr double kFramePoleCos = 0.99;
// Projected reference axes shorter than this switch to the next axis: below 1e-6 the
// projection keeps fewer than 10 significant digits of direction.
inline constexpr double kFramePoleProjection = 1e-6;

struct VertexFrames {
  std::vector<Eigen::Vector3d> face_normals;  // unit, right-hand rule over the corners
  std::vector<double> face_areas;
  std::vector<Eigen::Vector3d> normals;       // per vertex, unit (z axis of the frame)
  std::vector<Eigen::Vector3d> tangents;      // per vertex, unit (x axis)
  std::vector<Eigen::Vector3d> bitangents;    // per vertex, unit (y axis) = normal x tangent
  int reference_axis = 0;                     // 0 = X, 1 = Y, 2 = Z (see the rule above)

  // Direction `d` (world) in vertex v's frame: (d.x, d.y, d.z).
  Eigen::Vector3d to_local(int v, const Eigen::Vector3d& d) const {
    return {d.dot(tangents[v]), d.dot(bitangents[v]), d.dot(normals[v])};
  }
};

VertexFrames GenVerInfo(const Mesh& mesh);

// The frame rule for one normal with reference axis index `axis` (exposed for tests).
Eigen::Vector3d tangent_for_normal(const Eigen::Vector3d& n, int axis);

}  // namespace lfm
