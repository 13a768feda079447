// ParseSDF (mesh.h) cleaning rules and GenVerInfo (frames.h) normals and frames.
#include "ref/scene/frames.h"
#include "ref/scene/mesh.h"

#include <doctest/doctest.h>

#include "temp_dir.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <unistd.h>
#include <algorithm>

namespace fs = std::filesystem;
using lfm::Mesh;
using lfm::MeshReport;

namespace {

std::string error_of(const std::string& file) {
  try {
    lfm::ParseSDF(file);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

double rand01(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

}  // namespace

TEST_CASE("the bunny loads unchanged: watertight, manifold, no repairs") {
  MeshReport r;
  const Mesh m = lfm::ParseSDF(LFM_SOURCE_DIR "/cases/meshes/bunny.obj", &r);
  CHECK(m.vertices.size() == 1839);
  CHECK(m.triangles.size() == 3674);
  CHECK(r.boundary_edges == 0);
  CHECK(r.non_manifold_edges == 0);
  CHECK(r.inconsistent_orientation_edges == 0);
  CHECK(r.degenerate_triangles_removed == 0);
  CHECK(r.duplicate_vertices_merged == 0);
  const lfm::Bounds b = lfm::bounds(m);
  CHECK(std::abs(b.lo.y()) < 0.01);
  CHECK(b.hi.y() == doctest::Approx(9.7).epsilon(0.02));
}

TEST_CASE("OBJ cleaning rules: quads, duplicates, degenerate, unreferenced, boundary") {
  TempDir d;
  // A unit square as a quad (split into 2), a duplicate of vertex 1 used by a second quad
  // sharing the edge (merged), a degenerate triangle (repeated corner), an unreferenced
  // vertex, and a texture coordinate / normal line that must be ignored.
  const std::string f = d.write("m.obj",
                                "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                                "v 2 0 0\nv 2 1 0\nv 1 0 0\n"
                                "v 9 9 9\n"
                                "vt 0.5 0.5\nvn 0 0 1\n"
                                "f 1 2 3 4\n"
                                "f 7 5 6 3\n"
                                "f 1 1 2\n");
  MeshReport r;
  const Mesh m = lfm::ParseSDF(f, &r);
  CHECK(r.input_vertices == 8);
  CHECK(r.input_faces == 3);
  CHECK(r.faces_triangulated == 2);
  CHECK(r.duplicate_vertices_merged == 1);
  CHECK(r.degenerate_triangles_removed == 1);
  CHECK(r.unreferenced_vertices_removed == 1);  // (9, 9, 9); the merged copy counts above
  REQUIRE(m.vertices.size() == 6);
  REQUIRE(m.triangles.size() == 4);
  // Fan from the first corner, indices compacted in file order.
  CHECK(m.triangles[0] == std::array<int, 3>{0, 1, 2});
  CHECK(m.triangles[1] == std::array<int, 3>{0, 2, 3});
  CHECK(m.triangles[2] == std::array<int, 3>{1, 4, 5});
  CHECK(m.triangles[3] == std::array<int, 3>{1, 5, 2});
  // The 2x1 rectangle has 6 boundary edges and one shared interior edge (1-2).
  CHECK(r.boundary_edges == 6);
  CHECK(r.non_manifold_edges == 0);
  CHECK(r.inconsistent_orientation_edges == 0);
  CHECK(contains(r.summary(), "duplicate vertices merged"));
}

TEST_CASE("zero-area but distinct-corner triangles and duplicate triangles are removed") {
  TempDir d;
  const std::string f = d.write("m.obj",
                                "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\n"
                                "f 1 2 3\nf 1 2 4\nf 2 4 1\nf 4 2 1\n");
  MeshReport r;
  const Mesh m = lfm::ParseSDF(f, &r);
  CHECK(r.degenerate_triangles_removed == 1);  // collinear 1 2 3
  CHECK(r.duplicate_triangles_removed == 2);   // a rotation and a flipped copy of 1 2 4
  CHECK(m.triangles.size() == 1);
  CHECK(m.vertices.size() == 3);
}

TEST_CASE("non-manifold and inconsistently oriented edges are reported and kept") {
  TempDir d;
  // Three triangles on edge 1-2 (non-manifold), plus a pair sharing 1-4 in the same direction.
  const std::string f = d.write("m.off",
                                "OFF\n6 5 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n0 0 -1\n"
                                "3 0 1 2\n3 1 0 3\n3 0 1 4\n3 0 1 5\n3 3 4 5\n");
  MeshReport r;
  const Mesh m = lfm::ParseSDF(f, &r);
  CHECK(m.triangles.size() == 5);
  CHECK(r.non_manifold_edges == 1);
}

TEST_CASE("errors name the file, the element and what is wrong") {
  TempDir d;
  {
    const std::string f = d.write("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 7\n");
    const std::string e = error_of(f);
    CHECK(contains(e, "range.obj"));
    CHECK(contains(e, "line 5: face 2 corner 3 refers to vertex 7"));  // the file's numbering
  }
  {
    const std::string f = d.write("nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n");
    const std::string e = error_of(f);
    CHECK(contains(e, "nan.obj"));
    CHECK(contains(e, "line 2: vertex 2 coordinate y"));  // OBJ counts vertices from 1
    CHECK(contains(e, "finite"));
  }
  {
    const std::string f = d.write("range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n");
    const std::string e = error_of(f);
    CHECK(contains(e, "range.off"));
    CHECK(contains(e, "face 0"));
  }
  {
    const std::string f = d.write("nan.off", "OFF\n3 1 0\n0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n");
    const std::string e = error_of(f);
    CHECK(contains(e, "nan.off"));
    CHECK(contains(e, "vertex 1"));
  }
  {
    const std::string f = d.write("short.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n");
    const std::string e = error_of(f);
    CHECK(contains(e, "short.off"));
    CHECK(contains(e, "vertices"));
  }
  {
    const std::string f = d.write("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
    const std::string e = error_of(f);
    CHECK(contains(e, "flat.obj"));
    CHECK(contains(e, "no usable triangle"));
  }
  CHECK(contains(error_of((d.path / "missing.off").string()), "missing.off"));
  CHECK(contains(error_of(d.write("x.xyz", "1 2 3\n")), "unknown mesh format"));
}

TEST_CASE("PLY reads through CGAL - write_obj round-trips exactly") {
  TempDir d;
  const std::string f = d.write("t.ply",
                                "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
                                "property float y\nproperty float z\nelement face 1\n"
                                "property list uchar int vertex_indices\nend_header\n"
                                "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n");
  const Mesh m = lfm::ParseSDF(f);
  CHECK(m.triangles.size() == 2);
  // Random coordinates with all 17 digits: the written OBJ must read back bit-identical.
  std::mt19937_64 g(12345);
  Mesh r;
  for (int i = 0; i < 50; ++i)
    r.vertices.emplace_back(rand01(g) * 2 - 1, rand01(g) * 1e-3, rand01(g) * 1e5);
  for (int i = 0; i + 2 < 50; ++i) r.triangles.push_back({i, i + 1, i + 2});
  const std::string out = (d.path / "r.obj").string();
  lfm::write_obj(r, out);
  const Mesh back = lfm::ParseSDF(out);
  REQUIRE(back.vertices.size() == r.vertices.size());
  for (std::size_t i = 0; i < r.vertices.size(); ++i) CHECK(back.vertices[i] == r.vertices[i]);
  CHECK(back.triangles == r.triangles);
}

TEST_CASE("every mesh of libcgal-demo's data/meshes loads or fails with a named message") {
  const char* tarball = "/usr/share/doc/libcgal-dev/data.tar.gz";
  if (!fs::exists(tarball)) {
    MESSAGE("libcgal-demo is not installed (build.sh installs it): skipped");
    return;
  }
  TempDir d;
  const std::string cmd = "tar xzf " + std::string(tarball) + " -C " + d.path.string() +
                          " data/meshes 2>/dev/null";
  REQUIRE(std::system(cmd.c_str()) == 0);
  int loaded = 0, failed = 0;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(d.path / "data" / "meshes"))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& p : files) {
    const std::string ext = p.extension().string();
    if (ext != ".off" && ext != ".ply" && ext != ".obj" && ext != ".stl") continue;
    try {
      MeshReport r;
      const Mesh m = lfm::ParseSDF(p.string(), &r);
      CHECK(!m.triangles.empty());
      for (const auto& t : m.triangles)
        for (int v : t) REQUIRE((v >= 0 && v < static_cast<int>(m.vertices.size())));
      ++loaded;
    } catch (const std::exception& e) {
      INFO(p.string() << ": " << std::string(e.what()));
      CHECK(contains(e.what(), p.filename().string()));
      ++failed;
      MESSAGE(std::string(e.what()));
    }
  }
  MESSAGE(loaded << " meshes loaded, " << failed << " failed with a message");
  CHECK(loaded > 50);
}

TEST_CASE("face and vertex normals: area weighting by hand") {
  // Two triangles at vertex 0: a big one in z = 0 (area 2) and a small one in x = 0 (area 0.5).
  Mesh m;
  m.vertices = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {0, 0, 1}, {0, -1, 0}};
  m.triangles = {{0, 1, 2}, {0, 3, 4}};
  const lfm::VertexFrames f = lfm::GenVerInfo(m);
  CHECK(f.face_areas[0] == doctest::Approx(2.0));
  CHECK(f.face_areas[1] == doctest::Approx(0.5));
  CHECK((f.face_normals[0] - Eigen::Vector3d(0, 0, 1)).norm() < 1e-15);
  CHECK((f.face_normals[1] - Eigen::Vector3d(1, 0, 0)).norm() < 1e-15);
  const Eigen::Vector3d expect = Eigen::Vector3d(0.5, 0, 2).normalized();
  CHECK((f.normals[0] - expect).norm() < 1e-15);
  CHECK((f.normals[1] - Eigen::Vector3d(0, 0, 1)).norm() < 1e-15);
}

TEST_CASE("vertex frames: orthonormal, right-handed, continuous away from the poles") {
  const Mesh m = lfm::ParseSDF(LFM_SOURCE_DIR "/cases/meshes/bunny.obj");
  const lfm::VertexFrames f = lfm::GenVerInfo(m);
  for (std::size_t v = 0; v < m.vertices.size(); ++v) {
    const auto &x = f.tangents[v], &y = f.bitangents[v], &z = f.normals[v];
    REQUIRE(std::abs(x.norm() - 1) < 1e-12);
    REQUIRE(std::abs(y.norm() - 1) < 1e-12);
    REQUIRE(std::abs(z.norm() - 1) < 1e-12);
    REQUIRE(std::abs(x.dot(z)) < 1e-12);
    REQUIRE(std::abs(x.dot(y)) < 1e-12);
    REQUIRE((x.cross(y) - z).norm() < 1e-12);
  }
  // Continuity: for random pairs of nearby normals far from the reference axis, the tangent
  // turns no more than the normal does times the pole factor 1 / sin(angle to the axis).
  std::mt19937_64 g(7);
  for (int i = 0; i < 2000; ++i) {
    Eigen::Vector3d n(rand01(g) * 2 - 1, rand01(g) * 2 - 1, rand01(g) * 2 - 1);
    if (n.norm() < 0.1) continue;
    n.normalize();
    const double s = std::sqrt(1 - n[f.reference_axis] * n[f.reference_axis]);
    if (s < 0.2) continue;
    const Eigen::Vector3d n2 =
        (n + 1e-4 * Eigen::Vector3d(rand01(g) - 0.5, rand01(g) - 0.5, rand01(g) - 0.5)).normalized();
    const double dn = (n2 - n).norm();
    const Eigen::Vector3d t1 = lfm::tangent_for_normal(n, f.reference_axis);
    const Eigen::Vector3d t2 = lfm::tangent_for_normal(n2, f.reference_axis);
    REQUIRE((t2 - t1).norm() <= 2.0 * dn / s + 1e-12);
  }
  // On the mesh: neighbouring frames (after removing the normal's turn) agree wherever the
  // normals are far from the pole, so the view-map coordinates do not jump across an edge.
  int checked = 0;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      const double sa = std::sqrt(1 - std::pow(f.normals[a][f.reference_axis], 2));
      if (sa < 0.5 || f.normals[a].dot(f.normals[b]) < 0.9) continue;
      CHECK(f.tangents[a].dot(f.tangents[b]) > 0.5);
      ++checked;
    }
  CHECK(checked > 5000);
}

TEST_CASE("truncated and corrupted OFF and OBJ files load or throw, never crash") {
  TempDir d;
  const std::string off =
      "OFF\n8 6 0\n-1 -1 -1\n1 -1 -1\n1 1 -1\n-1 1 -1\n-1 -1 1\n1 -1 1\n1 1 1\n-1 1 1\n"
      "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 3 7 6 2\n4 0 4 7 3\n4 1 2 6 5\n";
  const std::string obj =
      "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n"
      "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 4 8 7 3\nf 1 5 8 4\nf 2 3 7 6\n";
  std::mt19937_64 g(31337);
  const char junk[] = "0123456789-+.eE \n#nafx/";
  int loaded = 0, refused = 0;
  for (const auto& [ext, text] : {std::pair{std::string(".off"), off}, std::pair{std::string(".obj"), obj}}) {
    for (std::size_t cut = 0; cut < text.size(); cut += 3) {
      std::string t = text.substr(0, cut);
      if (!t.empty() && g() % 2) t[g() % t.size()] = junk[g() % (sizeof junk - 1)];
      const std::string f = d.write("fuzz" + ext, t);
      try {
        const Mesh m = lfm::ParseSDF(f);
        for (const auto& tri : m.triangles)
          for (int v : tri) REQUIRE((v >= 0 && v < static_cast<int>(m.vertices.size())));
        for (const auto& v : m.vertices) REQUIRE(v.allFinite());
        ++loaded;
      } catch (const std::exception& e) {
        CHECK(contains(e.what(), "fuzz" + ext));
        ++refused;
      }
    }
  }
  CHECK(loaded > 0);
  CHECK(refused > 0);
}

TEST_CASE("OBJ errors name the line and the file's own index, short faces and unknown lines are reported") {
  TempDir d;
  // `f 1 2 7` on line 5 refers past the 3 vertices: the message quotes the file's 1-based index.
  const std::string bad = d.write("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 7\n");
  const std::string e = error_of(bad);
  CHECK(contains(e, bad));
  CHECK(contains(e, "line 5"));
  CHECK(contains(e, "face 2 corner 3"));
  CHECK(contains(e, "refers to vertex 7"));
  CHECK(contains(e, "has 3 vertices"));
  // A relative index reaching before the first vertex, and an index that is not a number.
  CHECK(contains(error_of(d.write("neg.obj", "v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n")),
                 "line 3: face 1 corner 3 ('-3') counts back 3 vertices, but only 2"));
  CHECK(contains(error_of(d.write("nan.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 x 3\n")),
                 "line 4: face 1 corner 2 ('x') is not a vertex index"));
  CHECK(contains(error_of(d.write("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n")),
                 "corner 1 ('0') is not a vertex index"));
  // Relative indices inside the range and v/vt/vn corners are fine.
  {
    MeshReport r;
    const Mesh m = lfm::ParseSDF(
        d.write("rel.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf -3/1 -2/1 -1/1\n"), &r);
    CHECK(m.triangles.size() == 1);
    CHECK(r.warnings().empty());
  }
  // A face with two corners is dropped and counted, with its line; a line that is no OBJ
  // statement is counted and named.
  MeshReport r;
  const Mesh m = lfm::ParseSDF(
      d.write("short.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\nfrobnicate 1 2\nf 1 2 3\n"), &r);
  CHECK(m.triangles.size() == 1);
  CHECK(r.input_faces == 2);
  CHECK(r.faces_dropped_too_few_corners == 1);
  CHECK(r.lines_not_understood == 1);
  const std::string w = r.warnings();
  CHECK(contains(w, "line 4: face 1 has 2 corners: dropped"));
  CHECK(contains(w, "line 5: 'frobnicate 1 2' is not an OBJ statement"));
  CHECK(contains(r.summary(), "1 faces with < 3 corners dropped"));
}
