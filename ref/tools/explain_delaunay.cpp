// `lfm explain`, step 4: the Delaunay triangulation of a view map's points, for the picture.
// The only explain file that includes CGAL (slow to compile). It inserts the distinct points in
// the order view_resampling.cpp does (ascending slot, a point bit-identical to an earlier one
// dropped), with the same kernel, so the triangles are the ones the cell blends came from.
#include "ref/tools/explain_steps.h"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <numeric>

namespace lfm {

namespace {
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<int, Kernel>;
using FaceBase = CGAL::Triangulation_face_base_2<Kernel>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
using Delaunay = CGAL::Delaunay_triangulation_2<Kernel, Tds>;
using Point = Kernel::Point_2;
}  // namespace

std::vector<std::array<int, 3>> view_map_delaunay(const std::vector<Eigen::Vector2d>& points) {
  std::vector<int> by_coord(points.size());
  std::iota(by_coord.begin(), by_coord.end(), 0);
  std::stable_sort(by_coord.begin(), by_coord.end(), [&](int a, int b) {
    return std::make_pair(points[a].x(), points[a].y()) < std::make_pair(points[b].x(), points[b].y());
  });
  std::vector<char> keep(points.size(), 1);
  for (std::size_t k = 1; k < by_coord.size(); ++k)
    if (points[by_coord[k]] == points[by_coord[k - 1]]) keep[by_coord[k]] = 0;
  std::vector<std::array<int, 3>> out;
  if (std::count(keep.begin(), keep.end(), 1) < 3) return out;
  Delaunay dt;
  for (std::size_t s = 0; s < points.size(); ++s)
    if (keep[s]) dt.insert(Point(points[s].x(), points[s].y()))->info() = static_cast<int>(s);
  if (dt.dimension() < 2) return out;
  for (auto f = dt.finite_faces_begin(); f != dt.finite_faces_end(); ++f)
    out.push_back({f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()});
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace lfm
