// Vertices split along creases (ref/scene/creases.h).
#include "ref/scene/creases.h"
#include "ref/scene/frames.h"

#include "same_geometry.h"

#include <doctest/doctest.h>

#include <cmath>
#include <set>
#include <string>

namespace {

lfm::Mesh tetrahedron() {
  lfm::Mesh m;
  m.vertices = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  m.triangles = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
  return m;
}

// A fan of n triangles round vertex 0, the apex of a cone of height `height` over the unit circle.
lfm::Mesh cone(int n, double height) {
  lfm::Mesh m;
  m.vertices.push_back({0, 0, height});
  for (int k = 0; k < n; ++k) {
    const double a = 2 * M_PI * k / n;
    m.vertices.push_back({std::cos(a), std::sin(a), 0});
  }
  for (int k = 0; k < n; ++k) m.triangles.push_back({0, 1 + k, 1 + (k + 1) % n});
  return m;
}

}  // namespace

TEST_CASE("a tetrahedron's corners split into one vertex per face") {
  const lfm::Mesh m = tetrahedron();
  lfm::CreaseReport r;
  const lfm::Mesh s = lfm::split_creases(m, lfm::kCreaseAngleDegrees, &r);
  CHECK(r.crease_edges == 6);
  CHECK(r.vertices_split == 4);
  CHECK(r.vertices_added == 8);
  CHECK(s.vertices.size() == 12);
  check_same_geometry(m, s);
  // Every corner of every triangle is its own vertex: each sheet is one face.
  std::set<int> corners;
  for (const auto& t : s.triangles) corners.insert(t.begin(), t.end());
  CHECK(corners.size() == 12);
  // The lowest triangle of each sheet keeps the index; new vertices follow in vertex order.
  CHECK(s.triangles[0] == m.triangles[0]);
  CHECK(s.triangles[1][0] == 4);  // vertex 0's second sheet
  // Each split vertex's normal is its face's normal.
  const lfm::VertexFrames f = lfm::GenVerInfo(s);
  for (std::size_t t = 0; t < s.triangles.size(); ++t)
    for (int v : s.triangles[t]) CHECK((f.normals[v] - f.face_normals[t]).norm() < 1e-12);
}

TEST_CASE("the angle is a strict bound, and a smooth or flat mesh is returned unchanged") {
  // A cone with 8 faces: neighbouring normals differ by 21.0 degrees at height 0.5.
  const lfm::Mesh c = cone(8, 0.5);
  lfm::CreaseReport r;
  const lfm::Mesh s = lfm::split_creases(c, lfm::kCreaseAngleDegrees, &r);
  CHECK(r.crease_edges == 0);
  CHECK(s.vertices == c.vertices);
  CHECK(s.triangles == c.triangles);
  // At 10 degrees every fan edge is a crease: the apex becomes 8 vertices, the rim's vertices
  // (two faces each, one crease between them) 2 each.
  const lfm::Mesh fine = lfm::split_creases(c, 10.0, &r);
  CHECK(r.crease_edges == 8);
  CHECK(r.vertices_split == 9);
  CHECK(r.vertices_added == 7 + 8);
  check_same_geometry(c, fine);
}

TEST_CASE("a fold along two spokes splits the centre and the spokes' ends at the border, whatever the orientation") {
  // Four triangles round vertex 0: two in the plane z = 0, two in a plane at 45 degrees to it.
  lfm::Mesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 1}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 1}};
  lfm::CreaseReport r;
  const lfm::Mesh s = lfm::split_creases(m, 30.0, &r);
  CHECK(r.crease_edges == 2);    // 0-1 and 0-3; 0-2 and 0-4 join faces of one plane
  CHECK(r.vertices_split == 3);  // the centre, and vertices 1 and 3 where the fold meets the border
  CHECK(s.vertices.size() == 8);
  check_same_geometry(m, s);
  // At 50 degrees nothing is a crease.
  CHECK(lfm::split_creases(m, 50.0).vertices.size() == 5);
  // Triangle 1 reversed (inconsistent orientation across its edges): the same creases.
  lfm::Mesh flipped = m;
  flipped.triangles[1] = {0, 3, 2};
  lfm::CreaseReport rf;
  lfm::split_creases(flipped, 30.0, &rf);
  CHECK(rf.crease_edges == r.crease_edges);
  CHECK(rf.vertices_added == r.vertices_added);
}

namespace {

// A regular icosahedron (outward-facing): its 30 edges lie acos(sqrt(5) / 3) = 41.81 degrees
// apart in normal.
lfm::Mesh icosahedron() {
  const double p = (1 + std::sqrt(5.0)) / 2;
  lfm::Mesh m;
  m.vertices = {{-1, p, 0}, {1, p, 0}, {-1, -p, 0}, {1, -p, 0}, {0, -1, p}, {0, 1, p},
                {0, -1, -p}, {0, 1, -p}, {p, 0, -1}, {p, 0, 1}, {-p, 0, -1}, {-p, 0, 1}};
  m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                 {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                 {3, 8, 9},  {4, 9, 5},  {2, 4, 11},  {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  return m;
}

}  // namespace

TEST_CASE("count_edges_between: the cube's 12 edges at 90, its 6 diagonals flat, the icosahedron's 30 at 41.8") {
  const lfm::Mesh ico = icosahedron();
  const double angle = std::acos(std::sqrt(5.0) / 3) * 180 / M_PI;
  CHECK(angle == doctest::Approx(41.81).epsilon(1e-3));
  lfm::EdgeAngleCount c = lfm::count_edges_between(ico, 40, 60);
  CHECK(c.edges == 30);
  CHECK(c.two_faced == 30);
  CHECK(c.between == 30);
  CHECK(lfm::count_edges_between(ico, 41.9, 60).between == 0);
  CHECK(lfm::count_edges_between(ico, 0, 41.7).between == 0);
  // The count is what the crease angle splits: every edge a crease at 40, none at 60.
  lfm::CreaseReport r40, r60;
  lfm::split_creases(ico, 40, &r40);
  lfm::split_creases(ico, 60, &r60);
  CHECK(r40.crease_edges - r60.crease_edges == 30);
  // A cube of two triangles per face: 12 edges at 90 degrees, 6 face diagonals at 0.
  lfm::Mesh cube;
  cube.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  cube.triangles = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                    {2, 3, 7}, {2, 7, 6}, {1, 2, 6}, {1, 6, 5}, {0, 4, 7}, {0, 7, 3}};
  c = lfm::count_edges_between(cube, 60, 180);
  CHECK(c.edges == 18);
  CHECK(c.two_faced == 18);
  CHECK(c.between == 12);
  CHECK(lfm::count_edges_between(cube, 0, 60).between == 0);  // the diagonals: 0 is not above 0
  CHECK(lfm::count_edges_between(cube, 89, 91).between == 12);
  // A border edge (one face) is not counted among the two-faced ones.
  cube.triangles.pop_back();
  c = lfm::count_edges_between(cube, 60, 180);
  CHECK(c.edges == 18);
  CHECK(c.two_faced == 15);
  CHECK(c.between == 10);
}
