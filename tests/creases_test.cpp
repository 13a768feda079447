// Vertices split along creases (ref/scene/creases.h).
#include "ref/scene/creases.h"
#include "ref/scene/frames.h"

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

void check_same_geometry(const lfm::Mesh& a, const lfm::Mesh& b) {
  REQUIRE(a.triangles.size() == b.triangles.size());
  for (std::size_t t = 0; t < a.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) CHECK(a.vertices[a.triangles[t][k]] == b.vertices[b.triangles[t][k]]);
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
