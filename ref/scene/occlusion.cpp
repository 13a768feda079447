#include "ref/scene/occlusion.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <vector>

namespace lfm {

struct OcclusionTester::Impl {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Triangle = K::Triangle_3;
  using Iterator = std::vector<Triangle>::const_iterator;
  using Primitive = CGAL::AABB_triangle_primitive<K, Iterator>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;
  std::vector<Triangle> triangles;
  Tree tree;
};

OcclusionTester::OcclusionTester(const Mesh& mesh) : impl_(std::make_unique<Impl>()) {
  using P = Impl::K::Point_3;
  auto pt = [&](int i) {
    const auto& v = mesh.vertices[i];
    return P(v.x(), v.y(), v.z());
  };
  impl_->triangles.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) impl_->triangles.emplace_back(pt(t[0]), pt(t[1]), pt(t[2]));
  impl_->tree.insert(impl_->triangles.cbegin(), impl_->triangles.cend());
  impl_->tree.build();
  impl_->tree.accelerate_distance_queries();
}

OcclusionTester::~OcclusionTester() = default;

bool OcclusionTester::segment_blocked(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  using K = Impl::K;
  const K::Segment_3 s(K::Point_3(a.x(), a.y(), a.z()), K::Point_3(b.x(), b.y(), b.z()));
  return impl_->tree.do_intersect(s);
}

}  // namespace lfm
