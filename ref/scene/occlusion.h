// Exact segment-against-mesh occlusion queries, shared by CalcVisibility (rule 4b: rays from a
// triangle toward the camera) and the scanner (shadow rays of self-shadowing materials).
// A CGAL AABB tree over the mesh's triangles with exact predicates, so a query's answer does not
// depend on rounding. This is the only translation unit that includes CGAL's AABB tree.
//
// Does not implement: distances or first-hit points (only "is the segment blocked"), dynamic
// meshes (build a new tester when the mesh changes).
#pragma once

#include "ref/scene/mesh.h"

#include <Eigen/Core>

#include <memory>

namespace lfm {

// Exact segment-against-mesh queries (CGAL AABB tree). Thread-safe for concurrent queries
// once built.
class OcclusionTester {
 public:
  explicit OcclusionTester(const Mesh& mesh);
  ~OcclusionTester();
  OcclusionTester(const OcclusionTester&) = delete;
  OcclusionTester& operator=(const OcclusionTester&) = delete;
  // True when the closed segment a-b touches any triangle of the mesh.
  bool segment_blocked(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lfm
