// CalcVisibility (visibility.h): the rule, on scenes whose answers are worked out by hand.
#include "ref/base/files.h"
#include "ref/resampling/unseen_surface.h"
#include "ref/resampling/visibility.h"
#include "ref/scanner/capture.h"
#include "ref/scene/case.h"
#include "ref/scene/frames.h"
#include "ref/scene/mesh.h"
#include "ref/scene/surface_ids.h"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

std::string case_path(const std::string& name) { return std::string(LFM_SOURCE_DIR) + "/cases/" + name; }

lfm::Visibility visibility_of(const lfm::Mesh& m, const std::vector<lfm::CameraView>& views,
                              bool exact_rays = true, int threads = 1, bool footprint = false) {
  lfm::Calibration c;
  c.views = views;
  lfm::VisibilityOptions o;
  o.exact_rays = exact_rays;
  o.threads = threads;
  o.footprint = footprint;
  return lfm::CalcVisibility(m, lfm::GenVerInfo(m), c, o);
}

}  // namespace

TEST_CASE("occluder case: the visible sets equal the ones computed by hand") {
  // meshes/occluder.obj: plate squares k = 0..3 (x in [-2 + k, -1 + k], triangles 2k, 2k + 1)
  // in z = 0; occluder (triangles 8, 9) in z = 1 over x in [0.5, 2.5], y in [-1.5, 1.5].
  // A ray from camera (cx, 0, cz) through occluder point (x0, y0, 1) meets z = 0 at
  // x = cx + cz / (cz - 1) (x0 - cx), so the occluder hides these x ranges of the plate:
  //   A (0, 0, 10):  [0.556, 2.78]  -> square 2 partly, 3 fully hidden
  //   C (-3, 0, 6):  [1.2, 3.6]     -> square 3 partly hidden
  //   D (4, 0, 6):   [-0.2, 2.2]    -> squares 1 partly, 2 and 3 fully hidden
  // (y is scaled by the same factor, 1.11 or 1.2 times 1.5 > 1: the whole plate height).
  //   B (0, 0, -10): behind everything, every triangle faces away.
  //   F (-1.5, 0, 4) looking at (-1.5, 0, 0), 32 degrees: half-width 1.14 at the plate, so
  //     only square 0 (x offsets +-0.5, y +-1) lies inside the image; the occluder is outside.
  const lfm::Case c = lfm::read_case(case_path("occluder.json"));
  const lfm::Mesh m = lfm::ParseSDF(c.mesh_path);
  REQUIRE(m.triangles.size() == 10);
  const auto views = lfm::rig_cameras(c, m);
  REQUIRE(views.size() == 5);
  const std::vector<std::vector<int>> expected = {
      {0, 1, 2, 3, 8, 9},        // A
      {},                        // B
      {0, 1, 2, 3, 4, 5, 8, 9},  // C
      {0, 1, 8, 9},              // D
      {0, 1},                    // F
  };
  for (bool rays : {true, false}) {
    const lfm::Visibility vis = visibility_of(m, views, rays);
    for (int v = 0; v < 5; ++v) {
      INFO("view " << v << " exact_rays " << rays);
      CHECK(vis.visible_triangles(v) == expected[v]);
    }
    CHECK(vis.views_of_triangle(0) == std::vector<int>{0, 2, 3, 4});
    CHECK(vis.views_of_triangle(7) == std::vector<int>{});
    const lfm::VisibilityStats s = lfm::visibility_stats(vis);
    CHECK(s.triangles_unseen == 2);  // square 3 (triangles 6, 7)
    CHECK(s.max_per_view == 8);
  }
}

TEST_CASE("cube seen along an axis: only the facing side - edge-on sides are not front-facing") {
  const lfm::Mesh m = lfm::ParseSDF(case_path("meshes/cube.obj"));
  const lfm::CameraView v = lfm::look_at_camera({0, 0, 8}, {0, 0, 0}, {0, 1, 0}, 40, 64, 64);
  const lfm::Visibility vis = visibility_of(m, {v});
  CHECK(vis.visible_triangles(0) == std::vector<int>{2, 3});  // the +z face
}

TEST_CASE("lens distortion moves a corner out of the image") {
  lfm::Mesh m;
  m.vertices = {{-0.5, -0.5, 0}, {1.6, -0.5, 0}, {-0.5, 0.5, 0}};
  m.triangles = {{0, 1, 2}};
  lfm::CameraView v = lfm::look_at_camera({0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 40, 64, 64);
  REQUIRE(v.project(m.vertices[1])->x() < 63);
  CHECK(visibility_of(m, {v}).visible_triangles(0) == std::vector<int>{0});
  v.k1 = 2.0;  // r^2 = 0.1124: radial factor 1.22 pushes u from 59.6 to 66
  REQUIRE(v.project(m.vertices[1])->x() > 63);
  CHECK(visibility_of(m, {v}).visible_triangles(0).empty());
}

TEST_CASE("an occluder thinner than the sample spacing is found by the exact rays") {
  // A big triangle with its centroid at the origin, and a tiny triangle (1e-3 across, about
  // 0.01 pixel) at (0, 0, 4) on the centroid's ray to the camera at (0, 0, 8). The origin
  // projects to (31.5, 31.5), a quarter pixel diagonal away from the nearest samples.
  lfm::Mesh m;
  m.vertices = {{-1, -1, 0}, {2, -1, 0}, {-1, 2, 0}, {-5e-4, -5e-4, 4}, {5e-4, -5e-4, 4}, {0, 5e-4, 4}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  const lfm::CameraView v = lfm::look_at_camera({0, 0, 8}, {0, 0, 0}, {0, 1, 0}, 40, 64, 64);
  CHECK(visibility_of(m, {v}, false).visible_triangles(0) == std::vector<int>{0});
  CHECK(visibility_of(m, {v}, true).visible_triangles(0).empty());
  // The tiny triangle covers no sample: not visible (no pixel of it in the view).
  CHECK(!visibility_of(m, {v}, true)(0, 1));
}

TEST_CASE("rule 5: a triangle that covers no sample is seen at its footprint unless a surface lies in front") {
  // The scene above with two more tiny triangles (1e-3 across): one 0.01 in front of the big
  // triangle's plane (camera depth 7.99, the big triangle 8 at its footprint), one 1 behind it
  // (depth 9: 1 further than the big triangle, beyond kSubSampleDepthPixels footprints, 4 * 9 /
  // 87.9 = 0.41), the camera's fx being 32 / tan(20 degrees) = 87.9 pixels.
  lfm::Mesh m;
  m.vertices = {{-1, -1, 0}, {2, -1, 0}, {-1, 2, 0}, {-5e-4, -5e-4, 4}, {5e-4, -5e-4, 4}, {0, 5e-4, 4},
                {0.3, 0.3, 0.01}, {0.301, 0.3, 0.01}, {0.3, 0.301, 0.01},
                {-0.3, -0.3, -1}, {-0.299, -0.3, -1}, {-0.3, -0.299, -1}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}, {9, 10, 11}};
  const lfm::CameraView v = lfm::look_at_camera({0, 0, 8}, {0, 0, 0}, {0, 1, 0}, 40, 64, 64);
  for (bool rays : {false, true}) {
    INFO("exact_rays " << rays);
    CHECK(visibility_of(m, {v}, rays, 1, false).visible_triangles(0) ==
          (rays ? std::vector<int>{} : std::vector<int>{0}));
    // With the footprint: the tiny occluder and the triangle just in front of the plane are
    // seen; the one behind the plane is not (the depth test, and the rays when on).
    const std::vector<int> seen = visibility_of(m, {v}, rays, 1, true).visible_triangles(0);
    CHECK(seen == (rays ? std::vector<int>{1, 2} : std::vector<int>{0, 1, 2}));
  }
}

TEST_CASE("rule 5 leaves a larger triangle seen edge-on unseen: a sliver, not a small triangle") {
  // Camera at z = 8 looking down -z (fx = 87.9 pixels). Triangles 0 and 1: the plane y = 0.1,
  // from z = 0 to z = -1, both windings (one is front-facing), seen 89.3 degrees from its
  // normal: 0.6 wide (about 6.6 pixels) and 0.12 pixels tall, between two rows of samples, so it
  // covers none. Triangle 2: the tiny triangle of the tests above (0.02 pixels across).
  lfm::Mesh m;
  m.vertices = {{-0.3, 0.1, 0}, {0.3, 0.1, 0}, {0, 0.1, -1}, {-5e-4, -5e-4, 4}, {5e-4, -5e-4, 4}, {0, 5e-4, 4}};
  m.triangles = {{0, 1, 2}, {0, 2, 1}, {3, 4, 5}};
  const lfm::CameraView v = lfm::look_at_camera({0, 0, 8}, {0, 0, 0}, {0, 1, 0}, 40, 64, 64);
  const std::vector<lfm::ScreenVertex> sv = lfm::project_vertices(m, v);
  const double width = std::hypot(sv[1].u - sv[0].u, sv[1].v - sv[0].v);
  CHECK(width > lfm::kFootprintMaxEdgePixels);  // an edge longer than the limit
  CHECK(std::abs(sv[2].v - sv[0].v) < 0.5);     // thinner than the sample spacing
  for (bool rays : {false, true}) {
    INFO("exact_rays " << rays);
    CHECK(visibility_of(m, {v}, rays, 1, false).visible_triangles(0).empty());  // no sample covered
    CHECK(visibility_of(m, {v}, rays, 1, true).visible_triangles(0) == std::vector<int>{2});
  }
}

TEST_CASE("rule 5's trace: the pairs it admits with and without the edge limit, by angle and longest edge") {
  // The scene above: the sliver (one winding front-facing, 89.3 degrees from its normal, an
  // edge of about 6.6 pixels) and the tiny triangle (facing the camera, 0 degrees).
  lfm::Mesh m;
  m.vertices = {{-0.3, 0.1, 0}, {0.3, 0.1, 0}, {0, 0.1, -1}, {-5e-4, -5e-4, 4}, {5e-4, -5e-4, 4}, {0, 5e-4, 4}};
  m.triangles = {{0, 1, 2}, {0, 2, 1}, {3, 4, 5}};
  lfm::Calibration c;
  c.views = {lfm::look_at_camera({0, 0, 8}, {0, 0, 0}, {0, 1, 0}, 40, 64, 64)};
  const lfm::VertexFrames frames = lfm::GenVerInfo(m);
  const std::vector<lfm::ScreenVertex> sv = lfm::project_vertices(m, c.views[0]);
  const auto longest = [&](int t) {
    double e = 0;
    for (int k = 0; k < 3; ++k) {
      const lfm::ScreenVertex &a = sv[m.triangles[t][k]], &b = sv[m.triangles[t][(k + 1) % 3]];
      e = std::max(e, std::hypot(a.u - b.u, a.v - b.v));
    }
    return e;
  };
  lfm::VisibilityOptions off, limited, unlimited;
  off.footprint = false;
  unlimited.footprint_max_edge_pixels = std::numeric_limits<double>::infinity();
  CHECK(limited.footprint_max_edge_pixels == lfm::kFootprintMaxEdgePixels);  // the default
  const lfm::Visibility without = lfm::CalcVisibility(m, frames, c, off);
  const lfm::Visibility with = lfm::CalcVisibility(m, frames, c, limited);
  const lfm::Visibility all = lfm::CalcVisibility(m, frames, c, unlimited);
  REQUIRE(without.visible_triangles(0).empty());
  REQUIRE(with.visible_triangles(0) == std::vector<int>{2});
  const std::vector<int> seen = all.visible_triangles(0);
  REQUIRE(seen.size() == 2);  // the front-facing winding of the sliver and the tiny triangle
  CHECK(seen[1] == 2);
  const int sliver = seen[0];

  const lfm::FootprintAdmitted a = lfm::footprint_admitted(m, frames, c, with, without);
  CHECK(a.pairs == 1);
  CHECK(a.angle_histogram == std::array<long long, lfm::kFootprintTraceBins>{1, 0, 0, 0, 0, 0, 0, 0, 0});
  CHECK(a.median_longest_edge == doctest::Approx(longest(2)).epsilon(1e-12));
  CHECK(a.median_longest_edge < 0.05);
  const lfm::FootprintAdmitted b = lfm::footprint_admitted(m, frames, c, all, without);
  CHECK(b.pairs == 2);
  CHECK(b.angle_histogram == std::array<long long, lfm::kFootprintTraceBins>{1, 0, 0, 0, 0, 0, 0, 0, 1});
  CHECK(longest(sliver) > lfm::kFootprintMaxEdgePixels);
  CHECK(b.median_longest_edge == doctest::Approx((longest(2) + longest(sliver)) / 2).epsilon(1e-12));
  // Nothing admitted: no pairs, median 0; visibilities of another scene are refused.
  const lfm::FootprintAdmitted none = lfm::footprint_admitted(m, frames, c, without, without);
  CHECK(none.pairs == 0);
  CHECK(none.median_longest_edge == 0);
  lfm::Calibration two = c;
  two.views.push_back(c.views[0]);
  CHECK_THROWS_AS(lfm::footprint_admitted(m, frames, two, with, without), std::invalid_argument);
}

TEST_CASE("ring_view_counts: the views of each vertex map and of the all-but-one rule, by hand") {
  // Triangles 0 = (0, 1, 2) and 1 = (1, 3, 2) share the edge 1-2; triangle 2 = (4, 5, 6) is
  // seen by no view. View 0 sees triangles 0 and 1, view 1 only 0, view 2 only 1.
  lfm::Mesh m;
  m.vertices.assign(7, Eigen::Vector3d::Zero());
  m.triangles = {{0, 1, 2}, {1, 3, 2}, {4, 5, 6}};
  lfm::Visibility vis;
  vis.views = 3;
  vis.triangles = 3;
  vis.visible = {1, 1, 0, 1, 0, 0, 0, 1, 0};
  const lfm::RingViewCounts r = lfm::ring_view_counts(m, vis);
  CHECK(r.seen_ring == std::vector<int>{1, 2, 2, 1, 0, 0, 0});
  // Vertex 0: views 0 and 1 see its one triangle; vertices 1 and 2: only view 0 sees both.
  CHECK(r.map == std::vector<int>{2, 1, 1, 2, -1, -1, -1});
  // All but one: every view that sees one of the two, each missing the other once.
  CHECK(r.all_but_one == std::vector<int>{2, 3, 3, 2, 0, 0, 0});
  CHECK(r.missing == std::vector<long long>{0, 2, 2, 0, 0, 0, 0});
  vis.triangles = 2;
  CHECK_THROWS_AS(lfm::ring_view_counts(m, vis), std::invalid_argument);
}

TEST_CASE("bunny: independent of the thread count - every triangle seen, occlusion happens") {
  lfm::Case c = lfm::read_case(case_path("bunny.json"));
  c.rig.count = 24;
  c.rig.width = c.rig.height = 128;
  const lfm::Mesh m = lfm::ParseSDF(c.mesh_path);
  const auto views = lfm::rig_cameras(c, m);
  const lfm::Visibility a = visibility_of(m, views, true, 1);
  const lfm::Visibility b = visibility_of(m, views, true, 2);
  CHECK(a.visible == b.visible);
  const lfm::VisibilityStats s = lfm::visibility_stats(a);
  CHECK(s.triangles_unseen == 0);
  // Front-facing-and-inside alone would give about half the triangles per view; occlusion
  // (ears, legs) must remove some: count the front-facing ones and compare.
  const lfm::VertexFrames f = lfm::GenVerInfo(m);
  int front = 0, visible = 0;
  for (int v = 0; v < 24; ++v)
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      const auto& tri = m.triangles[t];
      const Eigen::Vector3d g = (m.vertices[tri[0]] + m.vertices[tri[1]] + m.vertices[tri[2]]) / 3.0;
      front += (views[v].center() - g).dot(f.face_normals[t]) > 0;
      visible += a(v, static_cast<int>(t));
    }
  CHECK(visible < front);
  CHECK(visible > 0.7 * front);
}

TEST_CASE("the surface-id buffer equals the coverage rule evaluated sample by sample, bit for bit") {
  // The rule of surface_ids.h written out pixel by pixel (inclusive edge functions, perspective-
  // correct depth, nearest wins, ties to the lower index): render_surface_ids must give the
  // same ids and depths at every sample (a faster loop there must keep every bit).
  lfm::Case c = lfm::read_case(case_path("bunny.json"));
  c.rig.count = 6;
  c.rig.width = c.rig.height = 96;
  const lfm::Mesh m = lfm::ParseSDF(c.mesh_path);
  for (const lfm::CameraView& view : lfm::rig_cameras(c, m)) {
    const std::span<const std::array<double, 2>> pattern(lfm::kSupersamplePattern);
    const lfm::SurfaceIdBuffer got = lfm::render_surface_ids(m, view, pattern);
    const int ns = static_cast<int>(pattern.size());
    const std::size_t n = static_cast<std::size_t>(view.width) * view.height * ns;
    std::vector<std::int32_t> id(n, -1);
    std::vector<double> depth(n, std::numeric_limits<double>::infinity());
    const std::vector<lfm::ScreenVertex> sv = lfm::project_vertices(m, view);
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      const lfm::ScreenVertex &a = sv[m.triangles[t][0]], &b = sv[m.triangles[t][1]], &cc = sv[m.triangles[t][2]];
      double area = (b.u - a.u) * (cc.v - a.v) - (b.v - a.v) * (cc.u - a.u);
      if (!a.in_front || !b.in_front || !cc.in_front || area == 0) continue;
      const double sign = area > 0 ? 1.0 : -1.0;
      area *= sign;
      // The triangle's box of pixels (its samples' offsets are within 0.375 of the centre).
      const double u0 = std::min({a.u, b.u, cc.u}), u1 = std::max({a.u, b.u, cc.u});
      const double v0 = std::min({a.v, b.v, cc.v}), v1 = std::max({a.v, b.v, cc.v});
      const int x0 = std::max(0, static_cast<int>(std::floor(u0)) - 1);
      const int x1 = std::min(view.width - 1, static_cast<int>(std::ceil(u1)) + 1);
      const int y0 = std::max(0, static_cast<int>(std::floor(v0)) - 1);
      const int y1 = std::min(view.height - 1, static_cast<int>(std::ceil(v1)) + 1);
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x)
          for (int s = 0; s < ns; ++s) {
            const double px = x + pattern[s][0], py = y + pattern[s][1];
            const double wa = sign * ((cc.u - b.u) * (py - b.v) - (cc.v - b.v) * (px - b.u));
            const double wb = sign * ((a.u - cc.u) * (py - cc.v) - (a.v - cc.v) * (px - cc.u));
            const double wc = sign * ((b.u - a.u) * (py - a.v) - (b.v - a.v) * (px - a.u));
            if (wa < 0 || wb < 0 || wc < 0) continue;
            const double z = area / (wa * (1 / a.z) + wb * (1 / b.z) + wc * (1 / cc.z));
            const std::size_t i = (static_cast<std::size_t>(y) * view.width + x) * ns + s;
            if (z < depth[i]) {
              depth[i] = z;
              id[i] = static_cast<std::int32_t>(t);
            }
          }
    }
    CHECK(got.triangle == id);
    REQUIRE(got.depth.size() == depth.size());
    CHECK(std::memcmp(got.depth.data(), depth.data(), depth.size() * sizeof(double)) == 0);
    CHECK(std::count_if(id.begin(), id.end(), [](std::int32_t t) { return t >= 0; }) > 1000);
  }
}

TEST_CASE("lfm visibility --json on the occluder case reports the hand-computed counts") {
  const std::string out = std::string(LFM_BINARY_DIR) + "/visibility_test_occluder.json";
  REQUIRE(std::system((std::string(LFM_EXE) + " visibility " + case_path("occluder.json") +
                       " --json > " + out).c_str()) == 0);
  const nlohmann::json j = nlohmann::json::parse(lfm::read_file(out));
  std::remove(out.c_str());
  CHECK(j["views"] == 5);
  CHECK(j["triangles"] == 10);
  CHECK(j["triangles_per_view"]["counts"] == nlohmann::json::array({6, 0, 8, 4, 2}));
  CHECK(j["views_per_triangle"]["counts"] ==
        nlohmann::json::array({4, 4, 2, 2, 1, 1, 0, 0, 3, 3}));  // A C D F; A C; C; -; A C D
  CHECK(j["views_per_triangle"]["unseen"] == 2);
  // Rule 5 changes nothing here (every triangle is larger than the samples), and --rings adds
  // the vertex maps' counts: every vertex has a seen ring triangle or is counted as having none.
  REQUIRE(std::system((std::string(LFM_EXE) + " visibility " + case_path("occluder.json") +
                       " --no-footprint-visibility --rings --json > " + out).c_str()) == 0);
  const nlohmann::json k = nlohmann::json::parse(lfm::read_file(out));
  std::remove(out.c_str());
  CHECK(k["views_per_triangle"] == j["views_per_triangle"]);
  CHECK(k["rings"]["vertices"] == lfm::ParseSDF(lfm::read_case(case_path("occluder.json")).mesh_path).vertices.size());
  CHECK(k["rings"]["maps"].get<int>() + k["rings"]["no_seen_ring"].get<int>() == k["rings"]["vertices"].get<int>());
  CHECK(k["rings"]["map"]["histogram"].size() == 8);
  // --footprint-trace: rule 5 admits nothing on this case, with its edge limit or without.
  REQUIRE(std::system((std::string(LFM_EXE) + " visibility " + case_path("occluder.json") +
                       " --footprint-trace --json > " + out).c_str()) == 0);
  const nlohmann::json f = nlohmann::json::parse(lfm::read_file(out));
  std::remove(out.c_str());
  CHECK(f["views_per_triangle"] == j["views_per_triangle"]);
  const nlohmann::json& trace = f["footprint_trace"];
  CHECK(trace["with_limit"]["max_edge_pixels"] == lfm::kFootprintMaxEdgePixels);
  CHECK(trace["without_limit"]["max_edge_pixels"].is_null());
  for (const char* key : {"with_limit", "without_limit"}) {
    CHECK(trace[key]["pairs"] == 0);
    CHECK(trace[key]["angle_histogram"] == nlohmann::json(std::vector<int>(lfm::kFootprintTraceBins, 0)));
    CHECK(trace[key]["median_longest_edge"] == 0);
  }
}
