#include "ref/scene/frames.h"

#include <cmath>

namespace lfm {

Eigen::Vector3d tangent_for_normal(const Eigen::Vector3d& n, int axis) {
  for (int attempt = 0; attempt < 3; ++attempt) {
    Eigen::Vector3d a = Eigen::Vector3d::Unit((axis + attempt) % 3);
    Eigen::Vector3d x = a - a.dot(n) * n;
    const double len = x.norm();
    if (len > kFramePoleProjection) return x / len;
  }
  return Eigen::Vector3d::UnitX();  // unreachable for a unit n: two axes cannot both be parallel
}

VertexFrames GenVerInfo(const Mesh& mesh) {
  VertexFrames f;
  const std::size_t nt = mesh.triangles.size(), nv = mesh.vertices.size();
  f.face_normals.resize(nt);
  f.face_areas.resize(nt);
  std::vector<Eigen::Vector3d> sum(nv, Eigen::Vector3d::Zero());
  std::vector<double> largest_area(nv, -1.0);
  std::vector<Eigen::Vector3d> largest_normal(nv, Eigen::Vector3d::UnitZ());
  for (std::size_t i = 0; i < nt; ++i) {
    const auto& t = mesh.triangles[i];
    const Eigen::Vector3d c = (mesh.vertices[t[1]] - mesh.vertices[t[0]])
                                  .cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    const double len = c.norm();
    f.face_areas[i] = 0.5 * len;
    f.face_normals[i] = len > 0 ? Eigen::Vector3d(c / len) : Eigen::Vector3d::UnitZ();
    for (int v : t) {
      sum[v] += 0.5 * c;  // area * unit normal = half the cross product
      if (f.face_areas[i] > largest_area[v]) {
        largest_area[v] = f.face_areas[i];
        largest_normal[v] = f.face_normals[i];
      }
    }
  }
  f.normals.resize(nv);
  for (std::size_t v = 0; v < nv; ++v) {
    const double len = sum[v].norm();
    // A sum far below the areas it adds up means the triangles cancel: the fold rule.
    f.normals[v] = (len > 1e-12 * std::max(largest_area[v], 0.0) && len > 0)
                       ? Eigen::Vector3d(sum[v] / len)
                       : largest_normal[v];
  }
  int counts[3] = {0, 0, 0};
  for (const auto& n : f.normals)
    for (int k = 0; k < 3; ++k)
      if (std::abs(n[k]) > kFramePoleCos) ++counts[k];
  f.reference_axis = 0;
  for (int k = 1; k < 3; ++k)
    if (counts[k] < counts[f.reference_axis]) f.reference_axis = k;
  f.tangents.resize(nv);
  f.bitangents.resize(nv);
  for (std::size_t v = 0; v < nv; ++v) {
    f.tangents[v] = tangent_for_normal(f.normals[v], f.reference_axis);
    f.bitangents[v] = f.normals[v].cross(f.tangents[v]);
  }
  return f;
}

}  // namespace lfm
