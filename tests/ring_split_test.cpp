// Vertices split where their rings share too few views (ref/resampling/ring_split.h).
#include "ref/resampling/ring_split.h"
#include "ref/pipeline/pipeline.h"
#include "ref/scene/case.h"
#include "ref/scene/creases.h"

#include "same_geometry.h"

#include <doctest/doctest.h>

#include <array>
#include <optional>
#include <stdexcept>
#include <vector>

namespace {

// Four triangles round vertex 0 (the apex over the square 1-2-3-4): t0 = (0,1,2),
// t1 = (0,2,3), t2 = (0,3,4), t3 = (0,4,1). Each pair of neighbours shares an edge at 0.
lfm::Mesh square_fan() {
  lfm::Mesh m;
  m.vertices = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 1}};
  return m;
}

// 10 views; views_of[t] the views that see triangle t.
lfm::Visibility visibility(const std::vector<std::vector<int>>& views_of) {
  lfm::Visibility v;
  v.views = 10;
  v.triangles = static_cast<int>(views_of.size());
  v.visible.assign(static_cast<std::size_t>(v.views) * v.triangles, 0);
  for (int t = 0; t < v.triangles; ++t)
    for (int u : views_of[t]) v.visible[static_cast<std::size_t>(u) * v.triangles + t] = 1;
  return v;
}

const std::vector<int> kFirstSix = {0, 1, 2, 3, 4, 5}, kLastSix = {4, 5, 6, 7, 8, 9};

}  // namespace

TEST_CASE("a ring whose two halves share two of six views splits between the halves") {
  // t0, t1 see views 0-5 and t2, t3 views 4-9: vertex 0's ring shares {4, 5}, 2 of the 6 of
  // its least-seen face, under half. Joined in order of shared views: t0 + t1 (6) and t2 + t3
  // (6) hold; t1 + t2 and t3 + t0 would share 2 < 3 and are refused. The rim vertices 1 and 3
  // sit between the halves (rings {t0, t3} and {t1, t2}: 2 of 6) and split too; 2 and 4 do not.
  const lfm::Mesh m = square_fan();
  lfm::RingSplitReport r;
  const lfm::Mesh s = lfm::split_unshared_rings(m, visibility({kFirstSix, kFirstSix, kLastSix, kLastSix}), 0.5, &r);
  CHECK(r.rings_poor == 3);
  CHECK(r.vertices_split == 3);
  CHECK(r.vertices_added == 3);
  REQUIRE(s.vertices.size() == 8);
  // New vertices in vertex order: 5 (vertex 0's second sheet), 6 (vertex 1's), 7 (vertex 3's).
  CHECK(s.triangles[0] == std::array<int, 3>{0, 1, 2});
  CHECK(s.triangles[1] == std::array<int, 3>{0, 2, 3});
  CHECK(s.triangles[2] == std::array<int, 3>{5, 7, 4});
  CHECK(s.triangles[3] == std::array<int, 3>{5, 4, 6});
  check_same_geometry(m, s);
}

TEST_CASE("a ring that shares its views is kept, and share 0 splits nothing") {
  const lfm::Mesh m = square_fan();
  lfm::RingSplitReport r;
  // Every face seen by the same views: nothing to split at any share.
  const lfm::Mesh same = lfm::split_unshared_rings(m, visibility({kFirstSix, kFirstSix, kFirstSix, kFirstSix}), 1.0, &r);
  CHECK(same.vertices.size() == m.vertices.size());
  CHECK(same.triangles == m.triangles);
  CHECK(r.rings_poor == 0);
  // The halves of the first case at share 0 and at a share the ring meets (2 of 6 >= 0.3 x 6).
  for (double share : {0.0, 0.3}) {
    const lfm::Mesh k = lfm::split_unshared_rings(m, visibility({kFirstSix, kFirstSix, kLastSix, kLastSix}), share, &r);
    CHECK(k.triangles == m.triangles);
    CHECK(r.vertices_added == 0);
  }
}

TEST_CASE("an unseen ring triangle joins a seen sheet and constrains nothing") {
  // t1 unseen: vertex 0's seen faces t0 (0-5), t2, t3 (4-9) share 2 of 6. t2 + t3 join; t3 + t0
  // is refused; t1 joins t0's sheet (the unseen pairs come last); then t1's sheet (t0's views)
  // and t2's share 2 < 3: refused. Sheets {t0, t1} and {t2, t3}, so t1 is drawn from a seen map.
  const lfm::Mesh m = square_fan();
  lfm::RingSplitReport r;
  const lfm::Mesh s = lfm::split_unshared_rings(m, visibility({kFirstSix, {}, kLastSix, kLastSix}), 0.5, &r);
  CHECK(s.triangles[0][0] == 0);
  CHECK(s.triangles[1][0] == 0);
  CHECK(s.triangles[2][0] == 5);
  CHECK(s.triangles[3][0] == 5);
  check_same_geometry(m, s);
}

TEST_CASE("a visibility of another mesh is refused") {
  CHECK_THROWS_AS(lfm::split_unshared_rings(square_fan(), visibility({kFirstSix})), std::invalid_argument);
}

TEST_CASE("split_input_ring_views splits the cube's corners and returns the visibility of its triangles") {
  // The cube case's 8 corners each join three faces at 90 degrees: the views that see all
  // three are few of those that see one, so every corner splits; the frames follow the mesh.
  lfm::PipelineInput in = lfm::case_geometry(lfm::read_case(LFM_SOURCE_DIR "/cases/cube.json"));
  const std::size_t before = in.mesh.vertices.size();
  const lfm::Mesh as_read = in.mesh;
  lfm::ResampleOptions ro;
  lfm::RingSplitReport r;
  const std::optional<lfm::Visibility> vis = lfm::split_input_ring_views(in, ro, lfm::kRingShareFraction, nullptr, &r);
  REQUIRE(vis);
  CHECK(vis->triangles == static_cast<int>(in.mesh.triangles.size()));
  CHECK(in.mesh.vertices.size() == before + r.vertices_added);
  CHECK(r.vertices_added > 0);
  CHECK(in.frames.normals.size() == in.mesh.vertices.size());
  check_same_geometry(as_read, in.mesh);
  // Share 0: nothing split, no visibility computed.
  lfm::PipelineInput plain = lfm::case_geometry(lfm::read_case(LFM_SOURCE_DIR "/cases/cube.json"));
  CHECK_FALSE(lfm::split_input_ring_views(plain, ro, 0));
  CHECK(plain.mesh.vertices.size() == before);
}
